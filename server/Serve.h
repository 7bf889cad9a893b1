#pragma once
// `bodhi serve`: the render server. One listening port serves REST (/api/v1, /metrics, the web
// client) and the WebSocket stream (/api/v1/stream). Nothing here includes GL: the renderer comes
// in through the factory, which the server calls on its one render thread.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "core/FrameRenderer.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

/// Creates the renderer from the server's settings (GPU, scenes, scene limits). Called exactly
/// once, on the render thread, which then owns it (and its GL context) and is the only thread
/// that calls render(). May throw: start() rethrows.
using RendererFactory =
    std::function<std::unique_ptr<bodhi::core::FrameRenderer>(const ServerConfig& config)>;

/// What `bodhi serve` runs once its flags are parsed (app/ServeCommand.cpp): serves until
/// SIGINT/SIGTERM, then drains (Server::drain, --drain-seconds). Returns 0 on a clean stop, 1 if
/// the server could not start.
int runServer(const ServerConfig& config, RendererFactory factory);

struct ServerStats {
    std::int64_t pendingFrames = 0;  ///< frames in WebSocket mailboxes or being written
    std::int64_t pendingBytes = 0;
    std::uint64_t framesRendered = 0;
    std::uint64_t framesSent = 0;
    std::uint64_t framesDropped = 0;
    std::int64_t wsConnections = 0;
    std::size_t sessions = 0;
};

/// The whole server, embeddable (tests start it on port 0).
class Server {
public:
    Server(ServerConfig config, RendererFactory factory);
    ~Server();  ///< stops
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    /// Starts the render thread (running the factory), binds and starts serving. Throws on a
    /// factory failure or a port that cannot be bound.
    void start();
    /// Stops accepting, ends the sessions, joins every thread. Idempotent.
    void stop();
    /// Graceful stop (SIGTERM): health turns 503, new work gets 503, the ports close, queued
    /// renders finish for up to `seconds`; then stop(), which answers what is left with 503.
    /// True when everything finished in time.
    bool drain(double seconds);

    int port() const;    ///< the bound HTTP (and, by default, WebSocket) port
    int wsPort() const;  ///< equals port() unless ServerConfig::wsPort asked for another
    std::string url() const;  ///< e.g. "http://127.0.0.1:8080"
    /// RLIMIT_NOFILE's soft limit when start() fitted the connection limits to it.
    std::uint64_t descriptorLimit() const;
    ServerStats stats() const;
    std::thread::id renderThreadId() const;
    const ServerConfig& config() const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace bodhi::server
