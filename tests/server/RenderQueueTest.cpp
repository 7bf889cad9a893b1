// The REST render queue: cheapest first by predicted cost, with no starvation, and renders
// whose client hung up dropped before they run. FakeRenderer sleeps a fixed time per megapixel
// and reports it as a timed pass, so the server's cost model has a device to learn; the sizes
// make the order visible in a few hundred milliseconds. A socket's frame still rendering when the
// socket closes is not encoded.
//
// Timing-sensitive: in bodhi_server_timing_tests, run serially by ctest.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <httplib.h>
#include <chrono>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

/// Cheap everywhere but the pixels: what the fake's one pass is paid for.
std::string desc(int side, int exposureTag) {
    return R"({"width": )" + std::to_string(side) + R"(, "height": )" + std::to_string(side) +
           R"(, "exposure": )" + std::to_string(0.1 + 0.01 * exposureTag) +
           R"(, "point_lights": {"count": 0}, "quality": {"shadow_map_size": 64,
              "sky_occlusion": false, "ssao_samples": 1, "ssao_blur_taps": 0}})";
}

struct Timed {
    int status = 0;
    double ms = 0.0;  ///< from the start of the test
    double predictedMs = 0.0;
};

std::future<Timed> post(int port, std::string body, Clock::time_point t0) {
    return std::async(std::launch::async, [=] {
        httplib::Client cli("127.0.0.1", port);
        cli.set_read_timeout(30s);
        Timed t;
        if (auto r = cli.Post("/api/v1/render", body, "application/json")) {
            t.status = r->status;
            if (r->has_header("X-Bodhi-Predicted-Ms"))
                t.predictedMs = std::stod(r->get_header_value("X-Bodhi-Predicted-Ms"));
        }
        t.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        return t;
    });
}

/// Sends a render request and closes the socket at once: a client that went away.
void postAndHangUp(int port, const std::string& body) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    const std::string req =
        "POST /api/v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        "Content-Type: application/json\r\nContent-Length: " +
        std::to_string(body.size()) + "\r\n\r\n" + body;
    ASSERT_EQ(::send(fd, req.data(), req.size(), MSG_NOSIGNAL), ssize_t(req.size()));
    ::close(fd);
}

FakeRenderer::Options perMegapixel(double ms) {
    FakeRenderer::Options o;
    o.msPerMegapixel = ms;
    return o;
}

std::uint64_t metric(int port, const std::string& name) {
    httplib::Client cli("127.0.0.1", port);
    const std::string body = cli.Get("/metrics")->body;
    const auto at = body.find("\n" + name + " ");
    return at == std::string::npos ? 0 : std::stoull(body.substr(at + name.size() + 2));
}

}  // namespace

// A 64² render queued behind two 1024² ones (~420 ms each) waits for the one rendering only.
TEST(RenderQueue, ASmallRenderQueuedBehindALargeOneGoesFirst) {
    TestServer srv(testConfig(), perMegapixel(400));
    for (int i = 0; i < 4; ++i) post(srv.port(), desc(64, 90 + i), Clock::now()).get();
    const auto t0 = Clock::now();
    auto first = post(srv.port(), desc(1024, 1), t0);
    std::this_thread::sleep_for(100ms);  // the first is rendering
    auto large = post(srv.port(), desc(1024, 2), t0);
    std::this_thread::sleep_for(50ms);
    auto small = post(srv.port(), desc(64, 3), t0);
    const Timed f = first.get(), l = large.get(), s = small.get();
    EXPECT_EQ(f.status, 200);
    EXPECT_EQ(l.status, 200) << "the large one still ran";
    EXPECT_EQ(s.status, 200);
    EXPECT_LT(s.ms, l.ms) << "the small render waited for the large one queued before it";
    EXPECT_LT(s.ms, f.ms + 300) << "first " << f.ms << " ms, small " << s.ms << " ms";
    EXPECT_GT(l.predictedMs, 10 * s.predictedMs);
}

// Small renders arriving without pause from two clients do not hold a large one back for
// longer than about its own predicted time: it ages ahead of them.
TEST(RenderQueue, ALargeRenderStillRunsWhileSmallOnesKeepComing) {
    TestServer srv(testConfig(), perMegapixel(400));
    for (int i = 0; i < 4; ++i) post(srv.port(), desc(64, 90 + i), Clock::now()).get();
    const auto t0 = Clock::now();
    std::atomic<bool> stop{false};
    std::atomic<int> smallDone{0};
    std::vector<std::thread> smalls;
    for (int c = 0; c < 2; ++c)
        smalls.emplace_back([&, c] {
            httplib::Client cli("127.0.0.1", srv.port());
            // Each 128² (~7 ms) distinct, so the frame cache answers none of them.
            for (int i = 0; !stop; ++i)
                if (auto r = cli.Post("/api/v1/render", desc(128, 1000 * (c + 1) + i % 900),
                                      "application/json");
                    r && r->status == 200)
                    ++smallDone;
        });
    std::this_thread::sleep_for(200ms);
    const Timed large = post(srv.port(), desc(1024, 5), t0).get();
    stop = true;
    for (auto& t : smalls) t.join();
    ASSERT_EQ(large.status, 200);
    EXPECT_GT(smallDone, 20) << "the small renders kept coming";
    // Queued at 200 ms: it waits at most about its predicted time, then renders (~420 ms).
    EXPECT_LT(large.ms, 200 + large.predictedMs + 420 + 500)
        << "predicted " << large.predictedMs << " ms";
}

// Three renders whose clients closed their connections while a 512² render (~520 ms at 2 s a
// megapixel) held the render thread are never rendered: a render asked for after them waits
// for the first one only.
TEST(RenderQueue, ARenderWhoseClientHungUpIsDroppedBeforeItRuns) {
    TestServer srv(testConfig(), perMegapixel(2000));
    post(srv.port(), desc(64, 90), Clock::now()).get();
    const int rendersBefore = srv.probe->renders;
    const auto t0 = Clock::now();
    auto first = post(srv.port(), desc(512, 1), t0);
    std::this_thread::sleep_for(100ms);
    for (int i = 0; i < 3; ++i) postAndHangUp(srv.port(), desc(256, 10 + i));
    std::this_thread::sleep_for(50ms);
    auto after = post(srv.port(), desc(256, 20), t0);
    const Timed f = first.get(), a = after.get();
    EXPECT_EQ(f.status, 200);
    EXPECT_EQ(a.status, 200);
    EXPECT_EQ(srv.probe->renders - rendersBefore, 2) << "the abandoned renders ran";
    EXPECT_EQ(metric(srv.port(), "bodhi_renders_abandoned_total"), 3u);
    // Alone it takes ~130 ms after the first; behind the abandoned three ~520 ms.
    EXPECT_LT(a.ms, f.ms + 350) << "first " << f.ms << " ms, after " << a.ms << " ms";
}

// A socket's session ends with the socket. A frame the render thread was working on when it
// closed (300 ms here) is not encoded: there is nobody left to send it to.
TEST(RenderQueue, AFrameOfASessionClosedWhileItRendersIsNotEncoded) {
    FakeRenderer::Options o;
    o.sleepMs = 300;
    TestServer srv(testConfig(), o);
    const std::string encodedMetric = R"(bodhi_encoded_total{encoder="turbojpeg"})";
    std::uint64_t encodedBefore = 0;
    int rendersBefore = 0;
    {
        WsClient ws;
        ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
        ws.send(R"({"type": "resize", "width": 64, "height": 64})");
        ASSERT_TRUE(ws.frameFor(0, 5s));
        std::this_thread::sleep_for(700ms);  // every frame asked so far is done and sent
        encodedBefore = metric(srv.port(), encodedMetric);
        rendersBefore = srv.probe->renders;
        ws.send(R"({"type": "camera", "seq": 1, "camera": {"fov_deg": 30}})");
        std::this_thread::sleep_for(100ms);  // its frame is rendering
    }  // the socket closes without a close frame
    std::this_thread::sleep_for(600ms);
    EXPECT_EQ(srv.probe->renders - rendersBefore, 1) << "the frame was rendering";
    EXPECT_EQ(metric(srv.port(), encodedMetric), encodedBefore) << "and then encoded anyway";
    EXPECT_EQ(srv.server->stats().sessions, 0u);
}
