#pragma once
// A loopback server on an ephemeral port backed by FakeRenderer, for REST and WebSocket tests.
#include <memory>

#include "server/Serve.h"
#include "tests/JpegFacts.h"
#include "tests/server/FakeRenderer.h"

namespace bodhi::test {

inline server::ServerConfig testConfig() {
    server::ServerConfig c;
    c.port = 0;
    c.maxSessions = 8;
    c.maxSize = 2048;
    c.ioThreads = 2;
    c.encodeThreads = 2;
    c.webRoot = "/nonexistent/bodhi-web-root";
    return c;
}

class TestServer {
public:
    explicit TestServer(server::ServerConfig config = testConfig(),
                        FakeRenderer::Options options = {})
        : probe(std::make_shared<FakeRendererProbe>()) {
        options.probe = probe;
        server = std::make_unique<server::Server>(config, [options](const server::ServerConfig&) {
            return std::make_unique<FakeRenderer>(options);
        });
        server->start();
    }
    int port() const { return server->port(); }

    std::shared_ptr<FakeRendererProbe> probe;
    std::unique_ptr<server::Server> server;
};

}  // namespace bodhi::test
