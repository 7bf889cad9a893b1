#pragma once
// A loopback server on an ephemeral port backed by FakeRenderer, for REST and WebSocket tests.
#include <cstdint>
#include <memory>
#include <span>

#include "server/Serve.h"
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

/// What a JPEG's header says: its first luma quantiser (which quality scaled the tables) and
/// SOF0's luma sampling factors (0x22: 4:2:0, 0x11: 4:4:4); -1 where the marker is missing.
struct JpegFacts {
    int lumaQuant0 = -1;
    int lumaSampling = -1;
};
inline JpegFacts jpegFacts(std::span<const std::uint8_t> j) {
    JpegFacts f;
    for (std::size_t i = 2; i + 4 <= j.size() && j[i] == 0xFF;) {
        const std::uint8_t m = j[i + 1];
        const std::size_t len = std::size_t(j[i + 2]) << 8 | j[i + 3];
        const std::size_t body = i + 4;
        if (m == 0xDA || body + len - 2 > j.size()) break;  // SOS: the tables are all before it
        if (m == 0xDB && len >= 67 && (j[body] & 0x0F) == 0) f.lumaQuant0 = j[body + 1];
        if (m == 0xC0 && len >= 11) f.lumaSampling = j[body + 7];  // P Y X Nf, then C HV Tq
        i = body + len - 2;
    }
    return f;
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
