#pragma once
// Transport-neutral HTTP request/response and the one error type of the API. The Beast layer
// (HttpConnection.cpp) converts to and from these; the REST routes (Api.cpp) never see Beast.
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace bodhi::core {
struct ValidationError;
}

namespace bodhi::server {

struct Request {
    std::string method;  ///< upper case, e.g. "GET"
    std::string path;    ///< percent-decoded, without the query
    std::map<std::string, std::string> query;
    std::vector<std::pair<std::string, std::string>> headers;  ///< names lower-cased
    std::string body;
    /// Set by the server after authentication (Access::authenticate): the owner id sessions
    /// are filed under. "" without auth.
    std::string owner;
    /// Set by the transport: whether the client has closed its connection (callable from any
    /// thread while the request is unanswered). Empty: never known to be gone.
    std::function<bool()> clientGone;

    /// Empty when absent.
    std::string_view header(std::string_view lowerName) const;
};

struct Response {
    int status = 200;
    std::string contentType = "application/json";
    std::string body;
    std::vector<std::pair<std::string, std::string>> headers;
};

using Responder = std::function<void(Response)>;

/// Every failure the API reports: HTTP status plus the stable JSON error code.
struct ApiError : std::runtime_error {
    ApiError(int httpStatus, std::string errorCode, const std::string& message,
             std::string fieldPath = {}, int retryAfter = 0)
        : std::runtime_error(message),
          status(httpStatus),
          code(std::move(errorCode)),
          field(std::move(fieldPath)),
          retryAfterS(retryAfter) {}
    int status;
    std::string code;
    std::string field;
    int retryAfterS;
    std::string allow;  ///< 405: the methods the resource has (the Allow header)
};

// The one place errors are formatted: {"error":{"code","message","field"}}.
ApiError fromValidation(const core::ValidationError& e);
/// Maps any exception (ApiError, ValidationError, other) to an ApiError; unknown ones become 500.
ApiError toApiError(std::exception_ptr e);
std::string errorJson(const ApiError& e);
Response errorResponse(const ApiError& e);

/// %XX decoding; '+' becomes a space only in query strings.
std::string percentDecode(std::string_view s, bool plusIsSpace = false);
/// Splits "a=1&b=2" into decoded pairs; later duplicates win.
std::map<std::string, std::string> parseQuery(std::string_view q);

}  // namespace bodhi::server
