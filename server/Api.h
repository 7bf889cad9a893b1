#pragma once
// The REST routes under /api/v1, /metrics and the static web client. Thin: each route parses
// with protocol/, asks RenderService, and answers; every failure becomes an ApiError and is
// formatted by errorResponse() (Http.cpp), so the error shape lives in one place.
#include <memory>
#include <string>

#include "server/Access.h"
#include "server/EncodePool.h"
#include "server/FrameCache.h"
#include "server/Http.h"
#include "server/Metrics.h"
#include "server/RenderService.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

class Api {
public:
    Api(const ServerConfig& config, RenderService& service, EncodePool& pool, Metrics& metrics);

    /// Answers `req` through `done`, now or later from another thread (renders). Never throws.
    void handle(Request req, Responder done);

    const Access& access() const { return mAccess; }

    /// Port the WebSocket listens on, as GET /api/v1/info reports it.
    void setPorts(int httpPort, int wsPort) {
        mHttpPort = httpPort;
        mWsPort = wsPort;
    }

private:
    void route(Request& req, const Responder& done);
    void render(const Request& req, const Responder& done);
    void sessions(const Request& req, const std::string& rest, const Responder& done);
    Response info() const;
    Response staticFile(const Request& req) const;

    const ServerConfig& mConfig;
    Access mAccess;
    RenderService& mService;
    EncodePool& mPool;
    Metrics& mMetrics;
    FrameCache mCache;
    int mHttpPort = 0;
    int mWsPort = 0;
};

/// A JSON 200 response.
Response jsonResponse(const nlohmann::json& j, int status = 200);

}  // namespace bodhi::server
