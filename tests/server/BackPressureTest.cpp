// Timing-sensitive: its own executable, run serially by ctest, so parallel tests do not skew the
// frame rates it compares.
#include <gtest/gtest.h>

#include <httplib.h>

#include <atomic>
#include <thread>

#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;

TEST(StreamTiming, ContinuousModeStreamsAtTheTargetRate) {
    test::TestServer srvObj;
    auto* srv = &srvObj;
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "resize", "width": 32, "height": 32})");
    ws.send(R"({"type": "stream", "fps": 40})");
    ASSERT_TRUE(ws.frame());
    const auto t0 = std::chrono::steady_clock::now();
    int frames = 0;
    while (std::chrono::steady_clock::now() - t0 < 1s && ws.frame(1000ms)) ++frames;
    EXPECT_GE(frames, 28);
    EXPECT_LE(frames, 46);
}

// The serving model's central promise: a client that stops reading costs a bounded amount of
// memory (its one-frame mailbox plus the frame being written) and does not slow anyone else.
TEST(StreamTiming, ANonReadingClientIsBoundedAndDoesNotSlowOthers) {
    test::FakeRenderer::Options opts;
    opts.noise = true;  // ~100 KB JPEGs: the stalled socket's kernel buffers fill quickly
    opts.sleepMs = 2;
    test::TestServer srv(test::testConfig(), opts);

    auto measure = [&](WsClient& reader, std::chrono::milliseconds span = 1500ms) {
        const auto t0 = std::chrono::steady_clock::now();
        int frames = 0;
        while (std::chrono::steady_clock::now() - t0 < span && reader.frame(1000ms)) ++frames;
        return frames;
    };
    WsClient reader;
    ASSERT_EQ(reader.connect(srv.port(), "/api/v1/stream"), 101);
    reader.send(R"({"type": "resize", "width": 64, "height": 64})");
    reader.send(R"({"type": "stream", "fps": 30})");
    ASSERT_TRUE(reader.frame());
    const int alone = measure(reader);

    // The stalled client: tiny receive buffer, big frames at a high rate, and it never reads.
    WsClient stalled;
    ASSERT_EQ(stalled.connect(srv.port(), "/api/v1/stream", 4096), 101);
    stalled.send(R"({"type": "patch", "width": 256, "height": 256, "stages": ["final", "depth"]})");
    stalled.send(R"({"type": "stream", "fps": 120})");
    std::int64_t maxPendingFrames = 0, maxPendingBytes = 0;
    std::atomic<bool> sampling{true};
    std::thread sampler([&] {
        while (sampling) {
            const auto s = srv.server->stats();
            maxPendingFrames = std::max(maxPendingFrames, s.pendingFrames);
            maxPendingBytes = std::max(maxPendingBytes, s.pendingBytes);
            std::this_thread::sleep_for(2ms);
        }
    });
    measure(reader, 500ms);  // let the stalled socket fill up; the reader keeps reading
    const auto renderedMid = srv.server->stats().framesRendered;
    const int withStalled = measure(reader);
    const auto renderedEnd = srv.server->stats().framesRendered;
    sampling = false;
    sampler.join();

    RecordProperty("alone", alone);
    RecordProperty("with_stalled", withStalled);
    RecordProperty("rendered_during", static_cast<int>(renderedEnd - renderedMid));
    RecordProperty("max_pending_bytes", static_cast<int>(maxPendingBytes));
    RecordProperty("dropped", static_cast<int>(srv.server->stats().framesDropped));
    // Each socket holds at most its mailbox frame plus the one being written.
    EXPECT_LE(maxPendingFrames, 4);
    EXPECT_LE(maxPendingBytes, 4 * 2 * (256 * 256 * 4 + 1024));
    EXPECT_GE(withStalled, alone * 8 / 10) << "alone " << alone << ", with stalled " << withStalled;
    EXPECT_GE(alone, 35);  // 30 fps for 1.5 s, with slack for a loaded 2-core machine
    // Renders stop for the stalled socket once its mailbox is full: during the 1.5 s only the
    // reader's ~45 frames (and a handful for the stalled one) are rendered, not 180 more.
    EXPECT_LT(renderedEnd - renderedMid, static_cast<std::uint64_t>(withStalled + 20));
}

// A client that stops reading holds at most --max-bytes-in-flight in the kernel before its
// session stops rendering for it, however large the kernel's buffers would grow.
TEST(StreamTiming, ANonReaderStopsRenderingAfterItsBytesInFlight) {
    test::FakeRenderer::Options opts;
    opts.noise = true;  // 256x256 noise: ~150 KB a frame
    auto cfg = test::testConfig();
    cfg.maxBytesInFlight = 64 * 1024;
    test::TestServer srv(cfg, opts);
    WsClient stalled;  // default (autotuned, megabytes) receive buffer; never reads after hello
    ASSERT_EQ(stalled.connect(srv.port(), "/api/v1/stream"), 101);
    auto hello = stalled.text("hello");
    ASSERT_TRUE(hello);
    stalled.send(R"({"type": "patch", "width": 256, "height": 256})");
    stalled.send(R"({"type": "stream", "fps": 60})");
    std::this_thread::sleep_for(1500ms);
    httplib::Client cli("127.0.0.1", srv.port());
    const auto s = nlohmann::json::parse(
        cli.Get("/api/v1/sessions/" + (*hello)["session"].get<std::string>())->body);
    const int rendered = s["frames_rendered"];
    RecordProperty("rendered", rendered);
    // The first frames fill the allowance (one may exceed it on its own), one waits in the
    // mailbox, one may be encoding, and with frames in flight in the renderer (submit/poll) a
    // few already submitted when the bound trips still complete: without the bound, ~90 frames
    // render in 1.5 s at 60 fps (82 measured), and the kernel takes a dozen or more first.
    EXPECT_LE(rendered, 10);
    EXPECT_GE(rendered, 1);
    const std::string metrics = cli.Get("/metrics")->body;
    EXPECT_EQ(metrics.find("bodhi_ws_flight_pauses_total 0"), std::string::npos) << metrics;
}
