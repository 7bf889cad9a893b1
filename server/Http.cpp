#include "server/Http.h"

#include <nlohmann/json.hpp>

#include "core/Validate.h"

namespace bodhi::server {

std::string_view Request::header(std::string_view lowerName) const {
    for (const auto& [k, v] : headers)
        if (k == lowerName) return v;
    return {};
}

ApiError fromValidation(const core::ValidationError& e) {
    if (e.kind == core::ValidationError::Kind::UnknownStage)
        return ApiError(404, "unknown_stage", e.what(), e.field);
    return ApiError(400, e.field.empty() ? "bad_request" : "invalid_field", e.what(), e.field);
}

ApiError toApiError(std::exception_ptr p) {
    try {
        std::rethrow_exception(p);
    } catch (const ApiError& e) {
        return e;
    } catch (const core::ValidationError& e) {
        return fromValidation(e);
    } catch (const std::bad_alloc&) {
        return ApiError(503, "out_of_memory", "out of memory", {}, 1);
    } catch (const std::exception& e) {
        return ApiError(500, "internal", e.what());
    } catch (...) {
        return ApiError(500, "internal", "unknown error");
    }
}

std::string errorJson(const ApiError& e) {
    nlohmann::json j;
    j["error"] = {{"code", e.code}, {"message", e.what()}, {"field", e.field}};
    // Client-supplied text can reach messages: replace bad UTF-8 instead of throwing.
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Response errorResponse(const ApiError& e) {
    Response r;
    r.status = e.status;
    r.body = errorJson(e);
    if (e.retryAfterS > 0) r.headers.emplace_back("Retry-After", std::to_string(e.retryAfterS));
    if (e.status == 405 && !e.allow.empty()) r.headers.emplace_back("Allow", e.allow);
    // 426 names the protocol to upgrade to (RFC 9110 15.5.22).
    if (e.status == 426) r.headers.emplace_back("Upgrade", "websocket");
    if (e.status == 401) r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"bodhi\"");
    return r;
}

std::string percentDecode(std::string_view s, bool plusIsSpace) {
    auto hex = [](char c) -> int {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        if (c >= 'A' && c <= 'F') return c - 'A' + 10;
        return -1;
    };
    std::string out;
    out.reserve(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && hex(s[i + 1]) >= 0 && hex(s[i + 2]) >= 0) {
            out += static_cast<char>(hex(s[i + 1]) * 16 + hex(s[i + 2]));
            i += 2;
        } else if (s[i] == '+' && plusIsSpace) {
            out += ' ';
        } else {
            out += s[i];
        }
    }
    return out;
}

std::map<std::string, std::string> parseQuery(std::string_view q) {
    std::map<std::string, std::string> out;
    while (!q.empty()) {
        const auto amp = q.find('&');
        std::string_view part = q.substr(0, amp);
        q = amp == std::string_view::npos ? std::string_view{} : q.substr(amp + 1);
        if (part.empty()) continue;
        const auto eq = part.find('=');
        if (eq == std::string_view::npos)
            out[percentDecode(part, true)] = "";
        else
            out[percentDecode(part.substr(0, eq), true)] = percentDecode(part.substr(eq + 1), true);
    }
    return out;
}

}  // namespace bodhi::server
