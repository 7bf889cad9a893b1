#include "server/Access.h"

#include <algorithm>
#include <cctype>

namespace bodhi::server {

namespace {

std::string lower(std::string_view s) {
    std::string out(s);
    for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

/// "host:port" without a default port, lower case; "" when malformed.
std::string authority(std::string_view hostHeader, std::string_view scheme) {
    std::string a = lower(trim(hostHeader));
    if (scheme == "http" && a.ends_with(":80")) a.resize(a.size() - 3);
    if (scheme == "https" && a.ends_with(":443")) a.resize(a.size() - 4);
    return a;
}

/// The host name of a Host header: "[::1]:8080" -> "[::1]", "a.b:1" -> "a.b".
std::string hostName(std::string_view hostHeader) {
    std::string h = lower(trim(hostHeader));
    if (h.starts_with('[')) {
        const auto close = h.find(']');
        return close == std::string::npos ? h : h.substr(0, close + 1);
    }
    if (auto colon = h.rfind(':'); colon != std::string::npos) h.resize(colon);
    return h;
}

ApiError unauthorized() {
    // One message for a missing and a wrong token: nothing to learn from the difference.
    return ApiError(401, "unauthorized", "a valid bearer token is required");
}

}  // namespace

bool constantTimeEquals(std::string_view given, std::string_view expected) {
    if (expected.empty()) return false;
    unsigned diff = given.size() == expected.size() ? 0u : 1u;
    for (std::size_t i = 0; i < given.size(); ++i)
        diff |= static_cast<unsigned char>(given[i]) ^
                static_cast<unsigned char>(expected[i % expected.size()]);
    return diff == 0;
}

std::string Access::authenticate(const Request& r, bool upgrade) const {
    if (!authRequired()) return {};
    std::vector<std::string_view> offered;
    const std::string_view auth = trim(r.header("authorization"));
    if (auth.size() > 7 && lower(auth.substr(0, 7)) == "bearer ")
        offered.push_back(trim(auth.substr(7)));
    if (upgrade) {
        std::string_view protos = r.header("sec-websocket-protocol");
        while (!protos.empty()) {
            const auto comma = protos.find(',');
            const std::string_view p = trim(protos.substr(0, comma));
            protos =
                comma == std::string_view::npos ? std::string_view{} : protos.substr(comma + 1);
            if (p.starts_with(kWsBearerPrefix)) offered.push_back(p.substr(kWsBearerPrefix.size()));
        }
    }
    // Every offered value against every token, without stopping at a match.
    int match = -1;
    for (const auto& given : offered)
        for (std::size_t i = 0; i < mConfig.tokens.size(); ++i)
            if (constantTimeEquals(given, mConfig.tokens[i]) && match < 0)
                match = static_cast<int>(i);
    if (match < 0) throw unauthorized();
    return "t" + std::to_string(match);
}

bool Access::isPublic(const Request& r) const {
    if (r.path == "/api/v1/health") return mConfig.publicHealth;
    if (r.path == "/metrics") return mConfig.publicMetrics;
    if (r.path == "/api/v1/openapi.yaml") return true;  // the API's description, no data
    // The web client's own files: the page must load to ask for the token.
    return !r.path.starts_with("/api/");
}

void Access::checkHost(const Request& r) const {
    if (!isLoopbackHost(mConfig.host)) return;
    const std::string_view host = r.header("host");
    if (host.empty()) return;  // HTTP/1.0 tools; a browser always sends one
    const std::string name = hostName(host);
    // A page that rebinds its own name to 127.0.0.1 sends that name: only loopback literals,
    // localhost and the operator's names pass.
    if (isLoopbackHost(name)) return;
    for (const auto& h : mConfig.allowHosts)
        if (name == lower(h)) return;
    throw ApiError(403, "forbidden_host",
                   "Host '" + name.substr(0, 64) +
                       "' is not a name of this server (it listens on loopback; --allow-host "
                       "adds names)");
}

bool Access::crossOriginAllowed(std::string_view origin) const {
    for (const auto& o : mConfig.allowOrigins)
        if (o == "*" || lower(o) == lower(origin)) return true;
    return false;
}

bool Access::originAllowed(std::string_view origin, const Request& r) const {
    if (crossOriginAllowed(origin)) return true;
    const auto sep = origin.find("://");
    if (sep == std::string_view::npos) return false;  // "null" (sandboxed pages, files) included
    const std::string scheme = lower(origin.substr(0, sep));
    if (scheme != "http" && scheme != "https") return false;
    const std::string own = authority(r.header("host"), scheme);
    return !own.empty() && authority(origin.substr(sep + 3), scheme) == own;
}

void Access::checkOrigin(const Request& r) const {
    const std::string_view origin = r.header("origin");
    if (origin.empty()) return;  // not a browser: the token (if any) decides
    if (!originAllowed(origin, r))
        throw ApiError(
            403, "forbidden_origin",
            "Origin '" + std::string(origin.substr(0, 128)) + "' is not allowed (--allow-origin)");
}

std::vector<std::pair<std::string, std::string>> Access::corsHeaders(const Request& r) const {
    const std::string_view origin = r.header("origin");
    if (origin.empty() || !crossOriginAllowed(origin)) return {};
    return {{"Access-Control-Allow-Origin", std::string(origin)},
            {"Vary", "Origin"},
            {"Access-Control-Expose-Headers",
             "ETag, Location, Retry-After, X-Bodhi-Cache, X-Bodhi-Gpu-Ms, X-Bodhi-Gpu-Total-Ms, "
             "X-Bodhi-Readback-Ms, X-Bodhi-Render-Ms, X-Bodhi-Encode-Ms, X-Bodhi-Frame-Id, "
             "X-Bodhi-Stage, X-Bodhi-Quality, X-Bodhi-Quality-Settings, X-Bodhi-Quality-Note, "
             "X-Bodhi-Quality-Measured-Size"}};
}

Response Access::preflight(const Request& r) const {
    const std::string_view origin = r.header("origin");
    Response res;
    res.contentType.clear();
    if (origin.empty()) {
        res.status = 204;
        res.headers = {{"Allow", "GET, HEAD, POST, PATCH, DELETE, OPTIONS"}};
        return res;
    }
    if (!crossOriginAllowed(origin))
        throw ApiError(
            403, "forbidden_origin",
            "Origin '" + std::string(origin.substr(0, 128)) + "' is not allowed (--allow-origin)");
    res.status = 204;
    res.headers = corsHeaders(r);
    res.headers.emplace_back("Access-Control-Allow-Methods", "GET, HEAD, POST, PATCH, DELETE");
    res.headers.emplace_back("Access-Control-Allow-Headers",
                             "Authorization, Content-Type, If-None-Match");
    res.headers.emplace_back("Access-Control-Max-Age", "600");
    return res;
}

std::string Access::subprotocol(const Request& r) {
    std::string_view protos = r.header("sec-websocket-protocol");
    while (!protos.empty()) {
        const auto comma = protos.find(',');
        if (trim(protos.substr(0, comma)) == kWsSubprotocol) return std::string(kWsSubprotocol);
        protos = comma == std::string_view::npos ? std::string_view{} : protos.substr(comma + 1);
    }
    return {};
}

}  // namespace bodhi::server
