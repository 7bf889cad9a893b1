#include <gtest/gtest.h>

#include <httplib.h>

#include <thread>

#include "tests/server/TestServer.h"
#include "server/Session.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;

namespace {

class Stream : public ::testing::Test {
protected:
    void SetUp() override { srv = std::make_unique<test::TestServer>(); }
    std::unique_ptr<test::TestServer> srv;
};

/// Opens a stream on a new session and returns its first frame at width x height (seq 1).
std::optional<Message> openAt(WsClient& ws, int port, int width, int height) {
    if (ws.connect(port, "/api/v1/stream") != 101) return std::nullopt;
    ws.send(R"({"type": "resize", "seq": 1, "width": )" + std::to_string(width) +
            R"(, "height": )" + std::to_string(height) + "}");
    return ws.frameFor(1);
}

}  // namespace

TEST_F(Stream, ConnectingCreatesASessionSaysHelloAndSendsAFrame) {
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    auto hello = ws.text("hello");
    ASSERT_TRUE(hello);
    EXPECT_TRUE((*hello)["created"].get<bool>());
    EXPECT_EQ((*hello)["protocol_version"], protocol::kStreamVersion);
    EXPECT_EQ(srv->server->stats().sessions, 1u);

    ws.send(R"({"type": "resize", "seq": 1, "width": 160, "height": 90})");
    auto f = ws.frameFor(1);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->header.version, protocol::kStreamVersion);
    EXPECT_EQ(f->header.stage, core::Stage::Final);
    EXPECT_EQ(f->header.format, core::ImageFormat::Jpeg);
    EXPECT_EQ(f->header.width, 160u);
    EXPECT_EQ(f->header.height, 90u);
    EXPECT_EQ(f->header.payloadSize, f->data.size() - protocol::kFrameHeaderSize);
    const auto img = decode(*f);
    EXPECT_EQ(img.width, 160);
    EXPECT_EQ(img.height, 90);
}

// A client that says what it wants as it connects is not sent a frame of the default desc first
// (on a slow link a default 1080p frame costs seconds before the asked one can follow); one
// that says nothing gets the default after the server has waited kFirstMessageWaitMs for it.
TEST_F(Stream, AClientThatSaysItsSizeAtOnceGetsNoDefaultFrameFirst) {
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "resize", "seq": 1, "width": 48, "height": 32})");
    const auto hello = ws.text("hello");  // sent before any frame
    ASSERT_TRUE(hello);
    auto first = ws.frame();
    ASSERT_TRUE(first);
    EXPECT_EQ(first->header.inputSeq, 1u);
    EXPECT_EQ(first->header.width, 48u);
    // Not merely replaced in the socket's mailbox on a fast link: never rendered.
    httplib::Client cli("127.0.0.1", srv->port());
    const auto session = cli.Get("/api/v1/sessions/" + (*hello)["session"].get<std::string>());
    ASSERT_TRUE(session && session->status == 200);
    EXPECT_EQ(json::parse(session->body)["frames_rendered"], 1);

    WsClient quiet;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(quiet.connect(srv->port(), "/api/v1/stream"), 101);
    auto fallback = quiet.frame();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(fallback);
    EXPECT_EQ(fallback->header.inputSeq, 0u);
    EXPECT_GE(ms, 0.8 * server::kFirstMessageWaitMs);
}

TEST_F(Stream, AfterACameraMessageTheNextFrameEchoesItsSeqAndDiffers) {
    WsClient ws;
    auto before = openAt(ws, srv->port(), 64, 64);
    ASSERT_TRUE(before);
    for (std::uint64_t seq = 2; seq < 6; ++seq) {
        ws.send(R"({"type": "camera", "seq": )" + std::to_string(seq) + R"(, "camera": {"eye": [)" +
                std::to_string(seq) + ", 1, 2]}}");
        auto next = ws.frame();
        ASSERT_TRUE(next) << "no frame after input " << seq;
        EXPECT_EQ(next->header.inputSeq, seq) << "on-change mode: the next frame is this input's";
        EXPECT_GT(next->header.frameId, before->header.frameId);
        EXPECT_NE(decode(*next).rgba8, decode(*before).rgba8);
        before = next;
    }
}

// Per-pass timer queries cost a GPU frames (docs/benchmarks.md): session frames time their
// passes one in --pass-timing-every, a REST render always (its X-Bodhi-Gpu-Ms header).
TEST(StreamTiming, OneSessionFrameInNTimesItsPassesAndEveryRestRenderDoes) {
    auto config = testConfig();
    config.passTimingEvery = 4;
    TestServer srv(config);
    WsClient ws;
    ASSERT_TRUE(openAt(ws, srv.port(), 64, 64));
    for (std::uint64_t seq = 2; seq <= 12; ++seq) {
        ws.send(R"({"type": "camera", "seq": )" + std::to_string(seq) + R"(, "camera": {"eye": [)" +
                std::to_string(seq) + ", 1, 2]}}");
        ASSERT_TRUE(ws.frameFor(seq)) << seq;
    }
    const int sessionRenders = srv.probe->renders;
    ASSERT_GE(sessionRenders, 12);
    EXPECT_EQ(srv.probe->timedPasses, (sessionRenders + 3) / 4);  // frames 0, 4, 8, ...
    httplib::Client cli("127.0.0.1", srv.port());
    for (int i = 0; i < 3; ++i) {
        auto r = cli.Post("/api/v1/render", R"({"width": 32, "height": 32, "camera": {"eye": [)" +
                                                std::to_string(i + 3) + R"(, 1, 2]}})",
                          "application/json");
        ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "no answer");
    }
    EXPECT_EQ(srv.probe->renders, sessionRenders + 3);
    EXPECT_EQ(srv.probe->timedPasses, (sessionRenders + 3) / 4 + 3);
}

TEST(StreamTiming, EverySessionHasItsOwnFramesTimed) {
    // Two sessions served in turn with one frame in 2 timed: a count over all session frames
    // would time only the first session's; each session's own count times both.
    auto config = testConfig();
    config.passTimingEvery = 2;
    TestServer srv(config);
    WsClient a, b;
    ASSERT_TRUE(openAt(a, srv.port(), 64, 64));
    ASSERT_TRUE(openAt(b, srv.port(), 48, 48));
    for (std::uint64_t seq = 2; seq <= 5; ++seq)
        for (WsClient* ws : {&a, &b}) {
            ws->send(R"({"type": "camera", "seq": )" + std::to_string(seq) +
                     R"(, "camera": {"eye": [)" + std::to_string(seq) + ", 1, 2]}}");
            ASSERT_TRUE(ws->frameFor(seq)) << seq;
        }
    std::lock_guard lock(srv.probe->mutex);
    EXPECT_TRUE(srv.probe->timedWidths.count(64));
    EXPECT_TRUE(srv.probe->timedWidths.count(48));
}

TEST_F(Stream, AQualityMessageSwitchesTheJpegChroma) {
    WsClient ws;
    auto f = openAt(ws, srv->port(), 64, 48);
    ASSERT_TRUE(f);
    EXPECT_EQ(jpegFacts(f->payload()).lumaSampling, 0x22);
    ws.send(R"({"type": "quality", "seq": 2, "jpeg_chroma": "444"})");
    f = ws.frameFor(2);
    ASSERT_TRUE(f);
    EXPECT_EQ(jpegFacts(f->payload()).lumaSampling, 0x11);
    EXPECT_EQ(decode(*f).width, 64);
}

TEST(StreamRefinement, WaitsForARestOfTwiceTheFrameTimeAndIsDroppedWhenInputOvertakesIt) {
    // Frames take 300 ms: a refinement waits 600 ms of rest (not refine_ms = 60), and one that
    // input overtakes while it renders is never sent.
    FakeRenderer::Options slow;
    slow.sleepMs = 300;
    TestServer srv(testConfig(), slow);
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    auto hello = ws.text("hello");
    ASSERT_TRUE(hello);
    const std::string id = (*hello)["session"];
    ws.send(R"({"type": "resize", "width": 64, "height": 48})");  // refined, within the limits
    ws.send(R"({"type": "stream", "refine_ms": 60})");
    ws.send(R"({"type": "camera", "seq": 1, "camera": {"eye": [1, 1, 2]}})");
    ASSERT_TRUE(ws.frameFor(1));
    auto at = std::chrono::steady_clock::now();
    const auto still = ws.frame();
    ASSERT_TRUE(still);
    EXPECT_EQ(still->header.inputSeq, 1u);
    EXPECT_GE(std::chrono::steady_clock::now() - at, 800ms) << "600 ms of rest, then 300 to render";
    // Input while the next refinement renders (from 600 to 900 ms after its frame).
    ws.send(R"({"type": "camera", "seq": 2, "camera": {"eye": [2, 1, 2]}})");
    ASSERT_TRUE(ws.frameFor(2));
    std::this_thread::sleep_for(750ms);
    ws.send(R"({"type": "camera", "seq": 3, "camera": {"eye": [3, 1, 2]}})");
    const auto next = ws.frame();
    ASSERT_TRUE(next);
    EXPECT_EQ(next->header.inputSeq, 3u) << "the refinement of seq 2 was not sent";
    httplib::Client cli("127.0.0.1", srv.port());
    const auto info = json::parse(cli.Get("/api/v1/sessions/" + id)->body);
    EXPECT_EQ(info["frames_refined"], 2);
    EXPECT_EQ(info["refinements_dropped"], 1);
}

TEST_F(Stream, AViewAtRestIsSentOnceMoreRefined) {
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    auto hello = ws.text("hello");
    ASSERT_TRUE(hello);
    const std::string id = (*hello)["session"];
    ws.send(R"({"type": "resize", "width": 64, "height": 48})");
    ws.send(R"({"type": "stream", "refine_ms": 60})");
    for (std::uint64_t seq = 1; seq <= 2; ++seq) {
        ws.send(R"({"type": "camera", "seq": )" + std::to_string(seq) +
                R"(, "camera": {"eye": [)" + std::to_string(seq) + ", 1, 2]}}");
        const auto moving = ws.frameFor(seq);
        ASSERT_TRUE(moving);
        EXPECT_EQ(jpegFacts(moving->payload()).lumaSampling, 0x22) << "the interactive frame";
        EXPECT_EQ(jpegFacts(moving->payload()).lumaQuant0, 5) << "JPEG 85";
        const auto at = std::chrono::steady_clock::now();
        const auto still = ws.frame();
        ASSERT_TRUE(still);
        EXPECT_GE(std::chrono::steady_clock::now() - at, 40ms) << "after the view rested";
        EXPECT_EQ(still->header.inputSeq, seq);
        EXPECT_GT(still->header.frameId, moving->header.frameId);
        EXPECT_EQ(jpegFacts(still->payload()).lumaSampling, 0x11) << "4:4:4";
        EXPECT_EQ(jpegFacts(still->payload()).lumaQuant0, 2) << "JPEG 95";
        EXPECT_EQ(srv->probe->last().quality.supersample, 2);
        EXPECT_EQ(decode(*still).width, decode(*moving).width);
    }
    httplib::Client cli("127.0.0.1", srv->port());
    const auto info = json::parse(cli.Get("/api/v1/sessions/" + id)->body);
    EXPECT_EQ(info["refine_ms"], 60.0);
    EXPECT_EQ(info["frames_refined"], 2);
    EXPECT_NE(cli.Get("/metrics")->body.find("bodhi_frames_refined_total 2"), std::string::npos);
    EXPECT_FALSE(ws.frame(300ms)) << "one refinement a view, not one a period";
}

TEST_F(Stream, AVideoSessionsViewAtRestIsRefinedInItsHistoryNotSupersampled) {
    // quality.temporal auto accumulates a session's H.264 frames: the refinement of a resting
    // view reaches the renderer with the session's history, so it converges there and is not
    // supersampled (which would turn accumulation off).
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    ASSERT_TRUE(ws.text("hello"));
    ws.send(R"({"type": "patch", "seq": 1, "width": 64, "height": 48, "format": "h264"})");
    ws.send(R"({"type": "stream", "refine_ms": 60})");
    const auto moving = ws.frameFor(1);
    ASSERT_TRUE(moving);
    const auto still = ws.frame();
    ASSERT_TRUE(still);
    EXPECT_GT(still->header.frameId, moving->header.frameId);
    const core::FrameDesc d = srv->probe->last();
    EXPECT_NE(d.historyId, 0u);
    EXPECT_EQ(d.quality.supersample, 1);
    EXPECT_EQ(core::temporalOf(d), core::Temporal::Taa);
}

TEST_F(Stream, WithoutRefineMsOrWithAFrameRateNoFrameIsRefined) {
    WsClient ws;
    ASSERT_TRUE(openAt(ws, srv->port(), 64, 48));
    // A continuous stream would pay for the refinement every frame: fps wins.
    ws.send(R"({"type": "stream", "seq": 2, "fps": 20, "refine_ms": 10})");
    const auto end = std::chrono::steady_clock::now() + 400ms;
    int frames = 0;
    while (std::chrono::steady_clock::now() < end) {
        const auto f = ws.frame();
        ASSERT_TRUE(f);
        EXPECT_EQ(jpegFacts(f->payload()).lumaSampling, 0x22);
        ++frames;
    }
    EXPECT_GE(frames, 4);
    EXPECT_EQ(srv->probe->last().quality.supersample, 1);
    // Off (the default) on change only: the frame of an input, then nothing.
    ws.send(R"({"type": "stream", "seq": 3, "fps": 0, "refine_ms": 0})");
    ws.send(R"({"type": "camera", "seq": 4, "camera": {"eye": [3, 1, 2]}})");
    ASSERT_TRUE(ws.frameFor(4));
    EXPECT_FALSE(ws.frame(300ms));
}

TEST(StreamRefine, ARefinementWaitsBehindARestRender) {
    // Each render takes 200 ms. A's frame, then two REST renders queue; A's refinement falls due
    // while the first renders. Background work: the second REST render goes before it.
    FakeRenderer::Options slow;
    slow.sleepMs = 200;
    TestServer srv(testConfig(), slow);
    WsClient ws;
    ASSERT_TRUE(openAt(ws, srv.port(), 32, 32));
    ws.send(R"({"type": "stream", "refine_ms": 1})");
    const auto settled = ws.frame();  // the refinement of that view, at once: it has rested
    ASSERT_TRUE(settled);
    EXPECT_EQ(jpegFacts(settled->payload()).lumaSampling, 0x11);
    ws.send(R"({"type": "camera", "seq": 2, "camera": {"eye": [5, 1, 2]}})");
    std::this_thread::sleep_for(50ms);  // A's frame is rendering
    std::chrono::steady_clock::time_point restDone[2];
    std::vector<std::thread> rest;
    for (int i = 0; i < 2; ++i) {
        rest.emplace_back([&, i] {
            httplib::Client cli("127.0.0.1", srv.port());
            cli.set_read_timeout(10);
            auto r = cli.Post("/api/v1/render", R"({"width": 16, "height": 16})", "application/json");
            EXPECT_TRUE(r && r->status == 200);
            restDone[i] = std::chrono::steady_clock::now();
        });
        std::this_thread::sleep_for(30ms);
    }
    const auto moving = ws.frameFor(2);
    ASSERT_TRUE(moving);
    const auto refined = ws.frame(3000ms);
    const auto refinedAt = std::chrono::steady_clock::now();
    for (auto& t : rest) t.join();
    ASSERT_TRUE(refined);
    EXPECT_EQ(refined->header.inputSeq, 2u);
    EXPECT_EQ(jpegFacts(refined->payload()).lumaSampling, 0x11);
    EXPECT_LT(restDone[1], refinedAt) << "the second REST render waited behind the refinement";
}

TEST_F(Stream, ARefinementOverTheSizeLimitIsNotSent) {
    // testConfig's limit is 2048: a 1500-pixel frame supersampled twice would be 3000.
    WsClient ws;
    const auto f = openAt(ws, srv->port(), 1500, 16);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->header.width, 1500u);
    ws.send(R"({"type": "stream", "refine_ms": 20})");
    EXPECT_FALSE(ws.frame(300ms));
}

TEST_F(Stream, StreamSettingsAloneRenderNothing) {
    // fps and refine_ms change no picture: the last frame stays, and no GPU time goes to
    // rendering it again (a REST PATCH of them alike).
    WsClient ws;
    auto hello = ws.connect(srv->port(), "/api/v1/stream") == 101 ? ws.text("hello") : std::nullopt;
    ASSERT_TRUE(hello);
    ws.send(R"({"type": "resize", "seq": 1, "width": 32, "height": 32})");
    ASSERT_TRUE(ws.frameFor(1));
    std::this_thread::sleep_for(50ms);
    const int renders = srv->probe->renders;
    ws.send(R"({"type": "stream", "fps": 0})");
    httplib::Client cli("127.0.0.1", srv->port());
    const std::string id = (*hello)["session"];
    ASSERT_EQ(cli.Patch("/api/v1/sessions/" + id, R"({"fps": 0})", "application/json")->status, 200);
    EXPECT_FALSE(ws.frame(300ms));
    EXPECT_EQ(srv->probe->renders, renders);
}

TEST_F(Stream, SeveralStagesOfOneFrameArriveTogether) {
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "patch", "seq": 9, "width": 48, "height": 32, "format": "png",
                "stages": ["depth", "normals", "final"]})");
    auto f = ws.frameFor(9);
    ASSERT_TRUE(f);
    std::vector<core::Stage> got{f->header.stage};
    for (int i = 1; i < 3; ++i) {
        auto g = ws.frame();
        ASSERT_TRUE(g);
        EXPECT_EQ(g->header.frameId, f->header.frameId);
        EXPECT_EQ(g->header.stageCount, 3);
        EXPECT_EQ(g->header.format, core::ImageFormat::Png);
        EXPECT_EQ(codec::decodePng(g->payload()).width, 48);
        got.push_back(g->header.stage);
    }
    EXPECT_EQ(got, (std::vector<core::Stage>{core::Stage::Depth, core::Stage::Normals,
                                                 core::Stage::Final}));
}

TEST_F(Stream, TwoSocketsOnOneSessionGetTheSameFrameEncodedOnce) {
    WsClient a, b;
    ASSERT_EQ(a.connect(srv->port(), "/api/v1/stream"), 101);
    auto hello = a.text("hello");
    ASSERT_TRUE(hello);
    const std::string id = (*hello)["session"];
    ASSERT_EQ(b.connect(srv->port(), "/api/v1/stream?session=" + id), 101);
    auto helloB = b.text("hello");
    ASSERT_TRUE(helloB);
    EXPECT_FALSE((*helloB)["created"].get<bool>());
    EXPECT_EQ((*helloB)["session"], id);

    httplib::Client cli("127.0.0.1", srv->port());
    const auto encodesOf = [&] {
        // Every encoder's count: bodhi_encode_seconds_count{encoder="..."} N.
        const std::string m = cli.Get("/metrics")->body;
        int n = 0;
        for (auto p = m.find("bodhi_encode_seconds_count{"); p != std::string::npos;
             p = m.find("bodhi_encode_seconds_count{", p + 1))
            n += std::stoi(m.substr(m.find("} ", p) + 2));
        return n;
    };
    // Let the join frames settle, then one input must cost exactly one encode for both.
    a.send(R"({"type": "resize", "seq": 1, "width": 32, "height": 32})");
    std::optional<Message> fa, fb;
    fa = a.frameFor(1);
    fb = b.frameFor(1);
    ASSERT_TRUE(fa && fb);
    std::this_thread::sleep_for(100ms);
    const int encodes = encodesOf();
    a.send(R"({"type": "camera", "seq": 2, "camera": {"eye": [4, 4, 4]}})");
    fa = a.frame();
    fb = b.frame();
    ASSERT_TRUE(fa && fb);
    EXPECT_EQ(fa->header.inputSeq, 2u);
    EXPECT_EQ(fa->header.frameId, fb->header.frameId);
    // The same bytes but for the input path's last marks, which are each socket's own.
    EXPECT_EQ(fa->data.substr(0, protocol::kPathOffset), fb->data.substr(0, protocol::kPathOffset));
    EXPECT_EQ(fa->data.substr(protocol::kFrameHeaderSize),
              fb->data.substr(protocol::kFrameHeaderSize));
    EXPECT_EQ(encodesOf(), encodes + 1);
}

TEST_F(Stream, ABadMessageGetsAnErrorAndTheConnectionKeepsWorking) {
    WsClient ws, other;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    ASSERT_EQ(other.connect(srv->port(), "/api/v1/stream"), 101);
    ASSERT_TRUE(ws.frame());
    ASSERT_TRUE(other.frame());
    const std::pair<std::string, std::string> bad[] = {
        {"{not json", ""},
        {R"({"type": "warp"})", "type"},
        {R"({"type": "camera", "seq": 3, "camera": {"fov_deg": 1000}})", "camera.fov_deg"},
        {R"({"type": "stages", "stages": ["bloom"]})", "stages[0]"},
        {R"({"type": "resize", "width": 100000})", "width"},
        {R"({"type": "resize", "width": 4096})", "width"},
        {R"([])", ""},
        {std::string("\x00\x01 \xc3\xbc", 5), ""},  // valid UTF-8, not JSON
    };
    for (const auto& [text, field] : bad) {
        ws.send(text);
        auto e = ws.text("error");
        ASSERT_TRUE(e) << text;
        EXPECT_EQ((*e)["error"]["field"], field) << text;
        EXPECT_TRUE((*e)["error"]["code"].is_string());
    }
    auto withSeq = ws.texts;  // nothing pending
    ws.send(R"({"type": "camera", "seq": 3, "camera": {"fov_deg": 1000}})");
    auto e = ws.text("error");
    ASSERT_TRUE(e);
    EXPECT_EQ((*e)["seq"], 3) << "errors echo the message's seq";
    ws.sendBinary("BODH");
    auto be = ws.text("error");
    ASSERT_TRUE(be);
    EXPECT_EQ((*be)["error"]["code"], "bad_message");

    ws.send(R"({"type": "camera", "seq": 11, "camera": {"eye": [1, 1, 9]}})");
    auto f = ws.frameFor(11);
    ASSERT_TRUE(f) << "the connection still works";
    other.send(R"({"type": "camera", "seq": 1, "camera": {"eye": [2, 1, 9]}})");
    f = other.frameFor(1);
    ASSERT_TRUE(f) << "other sessions still work";

    ws.send(R"({"type": "stats"})");
    auto stats = ws.text("stats");
    ASSERT_TRUE(stats);
    EXPECT_EQ((*stats)["input_seq"], 11);
}

TEST_F(Stream, JoiningAnUnknownSessionIs404AndOverTheLimitIs503) {
    auto [status, body] = rawUpgrade(srv->port(), "/api/v1/stream?session=deadbeef");
    EXPECT_EQ(status, 404);
    EXPECT_EQ(json::parse(body)["error"]["code"], "unknown_session");
    EXPECT_EQ(rawUpgrade(srv->port(), "/api/v1/elsewhere").first, 404);
    WsClient declined;
    EXPECT_NE(declined.connect(srv->port(), "/api/v1/stream?session=deadbeef"), 101);

    httplib::Client cli("127.0.0.1", srv->port());
    for (int i = 0; i < 8; ++i) ASSERT_EQ(cli.Post("/api/v1/sessions", "", "")->status, 201);
    auto [fullStatus, fullBody] = rawUpgrade(srv->port(), "/api/v1/stream");
    EXPECT_EQ(fullStatus, 503);
    EXPECT_EQ(json::parse(fullBody)["error"]["code"], "too_many_sessions");
}

TEST_F(Stream, ARestSessionCanBeDrivenOverRestWhileWatchedOverWebSocket) {
    httplib::Client cli("127.0.0.1", srv->port());
    auto created = cli.Post("/api/v1/sessions", R"({"desc": {"width": 40, "height": 40}})",
                            "application/json");
    const std::string id = json::parse(created->body)["id"];
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream?session=" + id), 101);
    auto first = ws.frame();
    ASSERT_TRUE(first);
    EXPECT_EQ(first->header.width, 40u);
    ASSERT_EQ(
        cli.Patch("/api/v1/sessions/" + id,
                  R"({"seq": 77, "desc": {"camera": {"eye": [0, 3, 3]}}})", "application/json")
            ->status,
        200);
    auto next = ws.frame();
    ASSERT_TRUE(next);
    EXPECT_EQ(next->header.inputSeq, 77u);
    EXPECT_NE(decode(*next).rgba8, decode(*first).rgba8);

    ASSERT_EQ(cli.Delete("/api/v1/sessions/" + id)->status, 204);
    EXPECT_TRUE(ws.text("session_ended"));
}

TEST_F(Stream, ASocketCreatedSessionEndsWithItsSocket) {
    {
        WsClient ws;
        ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
        ASSERT_TRUE(ws.frame());
        EXPECT_EQ(srv->server->stats().sessions, 1u);
    }
    for (int i = 0; i < 100 && srv->server->stats().sessions != 0; ++i)
        std::this_thread::sleep_for(10ms);
    EXPECT_EQ(srv->server->stats().sessions, 0u);
    EXPECT_EQ(srv->server->stats().wsConnections, 0);
}

TEST_F(Stream, GarbageHttpGets400AndTheServerCarriesOn) {
    for (const std::string& junk :
         {std::string("GARBAGE\r\n\r\n"), std::string("\x16\x03\x01\x02", 4),
          std::string("GET / HTTP/1.1\r\nContent-Length: -5\r\n\r\n")}) {
        net::io_context ioc;
        tcp::socket sock(ioc);
        sock.connect(
            {net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(srv->port())});
        net::write(sock, net::buffer(junk));
        sock.shutdown(tcp::socket::shutdown_send);
        std::string reply;
        beast::error_code ec;
        char buf[4096];
        for (;;) {
            const std::size_t n = sock.read_some(net::buffer(buf), ec);
            if (ec) break;
            reply.append(buf, n);
        }
        EXPECT_TRUE(reply.empty() || reply.starts_with("HTTP/1.1 400")) << reply;
    }
    httplib::Client cli("127.0.0.1", srv->port());
    auto r = cli.Get("/api/v1/health");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
}

TEST(StreamAsync, FramesCompletedByALaterPollReachSocketsAndRestWithTheGpuEncoder) {
    FakeRenderer::Options o;
    o.async = true;
    o.gpuJpeg = true;
    TestServer srv(testConfig(), o);
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "resize", "seq": 1, "width": 64, "height": 48})");
    auto f = ws.frameFor(1);
    ASSERT_TRUE(f);
    for (std::uint64_t seq = 2; seq < 6; ++seq) {
        ws.send(R"({"type": "camera", "seq": )" + std::to_string(seq) + R"(, "camera": {"eye": [)" +
                std::to_string(seq) + ", 1, 2]}}");
        f = ws.frameFor(seq);
        ASSERT_TRUE(f) << "no frame after input " << seq;
        EXPECT_EQ(f->header.inputSeq, seq);
        EXPECT_EQ(decode(*f).width, 64);
    }
    httplib::Client cli("127.0.0.1", srv.port());
    auto r = cli.Post("/api/v1/render", R"({"width": 32, "height": 16})", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("X-Bodhi-Encoder"), "gpu_jpeg");
    // Renders, completions and the factory all ran on the one render thread.
    std::lock_guard lock(srv.probe->mutex);
    EXPECT_EQ(srv.probe->threads.size(), 1u);
}
