#pragma once
// What every connection (HTTP, WebSocket, the listener's refusals) reaches: the config, the
// REST router, the render service, the metrics and the connection limits. Owned by Serve; the
// connections hold a reference for their lifetime.
#include "server/Api.h"
#include "server/ConnectionTracker.h"
#include "server/Metrics.h"
#include "server/RenderService.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

struct NetServices {
    const ServerConfig& config;
    Api& api;
    RenderService& service;
    Metrics& metrics;
    ConnectionTracker& connections;
};

}  // namespace bodhi::server
