#pragma once
// Who may talk to the server, decided in one place for REST and the WebSocket upgrade alike:
// bearer tokens (which also name a session's owner), the Origin check against cross-site pages,
// the Host check against DNS rebinding, and the CORS answers for allowed origins.
#include <string>
#include <utility>
#include <vector>

#include "server/Http.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

/// The WebSocket subprotocol a browser offers (with the token as a second one:
/// `bodhi.bearer.<token>`), and the one the server answers with.
inline constexpr std::string_view kWsSubprotocol = "bodhi";
inline constexpr std::string_view kWsBearerPrefix = "bodhi.bearer.";

class Access {
public:
    explicit Access(const ServerConfig& config) : mConfig(config) {}

    bool authRequired() const { return !mConfig.tokens.empty(); }
    /// The caller's owner id: "" without auth (every caller is the same owner), else "t<index>"
    /// of the matching token (never the token). Throws ApiError 401 on a missing or wrong token.
    /// The token comes from `Authorization: Bearer`, or on an upgrade also from the subprotocol.
    std::string authenticate(const Request& r, bool upgrade) const;
    /// Paths answered without a token (the web client's files, health/metrics by flag).
    bool isPublic(const Request& r) const;
    /// Throws ApiError 403 `forbidden_host` when bound to loopback and Host names another host.
    void checkHost(const Request& r) const;
    /// Throws ApiError 403 `forbidden_origin` when an Origin is present and neither the page's
    /// own nor allowed. Used for state-changing methods and the WebSocket upgrade.
    void checkOrigin(const Request& r) const;
    /// CORS headers for a request from an allowed other origin (none otherwise).
    std::vector<std::pair<std::string, std::string>> corsHeaders(const Request& r) const;
    /// The answer to OPTIONS: a preflight from an allowed origin gets 204 and the CORS headers,
    /// one from another origin 403 with none.
    Response preflight(const Request& r) const;
    /// "bodhi" when the upgrade offered it (the server must then name it), else "".
    static std::string subprotocol(const Request& r);

private:
    bool originAllowed(std::string_view origin, const Request& r) const;
    bool crossOriginAllowed(std::string_view origin) const;
    const ServerConfig& mConfig;
};

/// Compares in time that depends only on `given`'s length, not on where it differs.
bool constantTimeEquals(std::string_view given, std::string_view expected);

}  // namespace bodhi::server
