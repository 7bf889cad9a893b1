// Health and metrics under a connection flood: every regular and probation slot is held by idle
// connections, four threads churn connections that each send a request at once, and a prober
// opens a new connection for every check and sends its request 20 ms after the handshake (as a
// health checker on a loaded host may). At least 50 of the 60 checks must be answered 200. The
// same run with the refusal waits and the monitoring reserve switched off (connections over the
// limit refused at once) is printed beside it, so the figures in docs/security.md can be
// reproduced.
//
// Timing-sensitive: in bodhi_server_timing_tests, run serially by ctest. About 7 s.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/TestServer.h"

using namespace bodhi;
using namespace bodhi::test;
using namespace std::chrono_literals;

namespace {

int connectTo(int port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    timeval tv{2, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

/// Sends `request` (after `delay`) and returns the status of the answer, 0 for none.
int ask(int port, const std::string& path, std::chrono::milliseconds delay,
        std::string* body = nullptr) {
    const int fd = connectTo(port);
    if (fd < 0) return 0;
    std::this_thread::sleep_for(delay);
    const std::string req =
        "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    int status = 0;
    if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
        char buf[512] = {};
        const ssize_t n = ::recv(fd, buf, sizeof buf - 1, MSG_WAITALL);
        if (n > 12 && std::strncmp(buf, "HTTP/1.1 ", 9) == 0) status = std::atoi(buf + 9);
        if (body && n > 0) *body = std::string(buf, static_cast<std::size_t>(n));
    }
    ::close(fd);
    return status;
}

struct FloodResult {
    int probes = 0, healthOk = 0, metricsOk = 0;
    std::string others;  ///< the other answers, "path:status" (0: none)
    std::uint64_t floodConnections = 0;
    double seconds = 0;
};

FloodResult flood(server::ServerConfig c) {
    TestServer srv(c);
    const int port = srv.port();
    std::atomic<bool> stop{false};
    // Idle holders: the regular slots, then probation (dropped after 1 s, so kept topped up).
    std::vector<std::thread> threads;
    threads.emplace_back([&] {
        std::deque<int> open;
        while (!stop) {
            const int fd = connectTo(port);
            if (fd >= 0) open.push_back(fd);
            while (open.size() > 300) {
                ::close(open.front());
                open.pop_front();
            }
            std::this_thread::sleep_for(10ms);
        }
        for (int fd : open) ::close(fd);
    });
    std::atomic<std::uint64_t> churned{0};
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&] {
            while (!stop) {
                ask(port, "/api/v1/info", 0ms);
                ++churned;
            }
        });
    std::this_thread::sleep_for(500ms);  // every slot taken
    FloodResult r;
    const auto start = std::chrono::steady_clock::now();
    const std::uint64_t churnedBefore = churned;
    for (int i = 0; i < 30; ++i) {
        ++r.probes;
        for (const char* path : {"/api/v1/health", "/metrics"}) {
            std::string body;
            const int status = ask(port, path, 20ms, &body);
            (path[1] == 'm' ? r.metricsOk : r.healthOk) += status == 200;
            if (status != 200) {
                const auto code = body.find("\"code\"");
                r.others += std::string(" ") + path + ":" + std::to_string(status) +
                            (code == std::string::npos ? "" : " " + body.substr(code, 110));
            }
        }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    r.floodConnections = churned - churnedBefore;
    stop = true;
    for (auto& t : threads) t.join();
    return r;
}

server::ServerConfig floodConfig() {
    auto c = testConfig();
    c.maxConnections = 32;
    c.maxConnectionsPerClient = 32;
    c.probationConnections = 8;
    c.headerTimeoutS = 30;
    return c;
}

}  // namespace

TEST(ConnectionFlood, HealthAndMetricsAnswer200WhileIdleAndChurningConnectionsHoldEverySlot) {
    auto before = floodConfig();
    before.refusalWaits = 0;  // refused at once from what has arrived
    before.monitorConnections = 0;
    const FloodResult a = flood(before);
    const FloodResult b = flood(floodConfig());
    std::printf("without refusal waits: health %d/%d, metrics %d/%d, %.0f flood connections/s\n",
                a.healthOk, a.probes, a.metricsOk, a.probes, a.floodConnections / a.seconds);
    std::printf("with them:             health %d/%d, metrics %d/%d, %.0f flood connections/s\n",
                b.healthOk, b.probes, b.metricsOk, b.probes, b.floodConnections / b.seconds);
    EXPECT_GT(b.floodConnections, 100u) << "the flood should have run";
    // Without the waits few of 60 get through; with them nearly all do (the rare misses are
    // 503s whose cause is not found, docs/security.md). At least 50 tells the two apart
    // without failing on those misses.
    EXPECT_GE(b.healthOk + b.metricsOk, 50) << b.others;
}
