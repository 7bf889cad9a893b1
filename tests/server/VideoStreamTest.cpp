#include <gtest/gtest.h>

#include <httplib.h>

#include <chrono>
#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "codec/Video.h"
#include "server/VideoStream.h"
#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;

namespace {

/// PSNR of the RGB channels, dB (the SSIM round trip is tests/codec/VideoTest.cpp's; this
/// executable also builds under the sanitizers, without the accuracy library).
double psnr(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    double se = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = double(a[i]) - double(b[i]);
        se += d * d;
        ++n;
    }
    return n == 0 || se == 0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

/// What the fake renderer draws for the session's desc, as the stream's truth.
std::vector<std::uint8_t> truthOf(const std::string& descPatch) {
    core::FrameDesc d;
    protocol::applyPatch(d, json::parse(descPatch));
    FakeRenderer r({});
    return r.render(d).stages.front().rgba8;
}

std::span<const std::uint8_t> payloadOf(const Message& m) {
    return m.payload();
}

class Video : public ::testing::Test {
protected:
    void SetUp() override { srv = std::make_unique<TestServer>(); }
    /// Opens a video session at 96x64 and returns its first frame (seq 1).
    std::optional<Message> open(WsClient& ws, const std::string& target = "/api/v1/stream") {
        if (ws.connect(srv->port(), target) != 101) return std::nullopt;
        ws.send(R"({"type":"patch","seq":1,"width":96,"height":64,"format":"h264"})");
        return ws.frameFor(1);
    }
    std::unique_ptr<TestServer> srv;
};

}  // namespace

TEST_F(Video, AnH264SessionStartsWithAKeyFrameAndEveryUnitDecodesToItsFrame) {
    WsClient ws;
    auto first = open(ws);
    ASSERT_TRUE(first);
    EXPECT_EQ(first->header.format, core::ImageFormat::H264);
    EXPECT_TRUE(first->header.flags & protocol::kFrameVideo);
    EXPECT_TRUE(first->header.flags & protocol::kFrameKey);
    EXPECT_TRUE(codec::video::containsIdr(payloadOf(*first)));
    EXPECT_GT(first->header.bitrateKbps, 0u);
    codec::video::Decoder dec;
    auto pic = dec.decode(payloadOf(*first));
    ASSERT_TRUE(pic);
    EXPECT_EQ(pic->width, 96);
    EXPECT_EQ(pic->height, 64);
    for (int seq = 2; seq < 8; ++seq) {
        const std::string camera =
            R"("camera":{"eye":[)" + std::to_string(1.0 + 0.3 * seq) + R"(,1.2,2.5]})";
        ws.send(R"({"type":"camera","seq":)" + std::to_string(seq) + "," + camera + "}");
        auto f = ws.frameFor(seq);
        ASSERT_TRUE(f) << "no frame for input " << seq;
        EXPECT_FALSE(f->header.flags & protocol::kFrameKey) << "a P-frame, not another IDR";
        auto p = dec.decode(payloadOf(*f));
        ASSERT_TRUE(p) << "unit " << seq << " did not decode";
        const auto truth = truthOf(R"({"width":96,"height":64,"format":"h264",)" + camera + "}");
        EXPECT_GE(psnr(truth, p->rgba8), 32.0) << seq;
    }
}

TEST_F(Video, AKeyframeMessageMakesTheNextUnitAnIdr) {
    WsClient ws;
    ASSERT_TRUE(open(ws));
    ws.send(R"({"type":"camera","seq":2,"camera":{"eye":[2,1,2]}})");
    auto p = ws.frameFor(2);
    ASSERT_TRUE(p);
    EXPECT_FALSE(p->header.flags & protocol::kFrameKey);
    ws.send(R"({"type":"keyframe","seq":3})");
    auto k = ws.frameFor(3);
    ASSERT_TRUE(k) << "a keyframe request alone renders the view again";
    EXPECT_TRUE(k->header.flags & protocol::kFrameKey);
    EXPECT_TRUE(codec::video::containsIdr(payloadOf(*k)));
}

TEST_F(Video, ASecondWatcherStartsAtAKeyFrameItCanDecode) {
    WsClient a;
    ASSERT_TRUE(open(a));
    auto hello = a.text("hello");
    ASSERT_TRUE(hello);
    const std::string id = (*hello)["session"];
    a.send(R"({"type":"camera","seq":2,"camera":{"eye":[2,1,2]}})");
    ASSERT_TRUE(a.frameFor(2));
    WsClient b;
    ASSERT_EQ(b.connect(srv->port(), "/api/v1/stream?session=" + id), 101);
    auto f = b.frame();
    ASSERT_TRUE(f);
    EXPECT_TRUE(f->header.flags & protocol::kFrameKey) << "the joiner's first unit";
    codec::video::Decoder dec;
    EXPECT_TRUE(dec.decode(payloadOf(*f)));
}

TEST_F(Video, OtherStagesOfAVideoFrameStayJpeg) {
    WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream"), 101);
    ws.send(
        R"({"type":"patch","seq":1,"width":96,"height":64,"format":"h264","stages":["depth","final"]})");
    auto a = ws.frameFor(1);
    auto b = ws.frame();
    ASSERT_TRUE(a && b);
    for (const auto* m : {&*a, &*b}) {
        if (m->header.stage == core::Stage::Final) {
            EXPECT_EQ(m->header.format, core::ImageFormat::H264);
        } else {
            EXPECT_EQ(m->header.format, core::ImageFormat::Jpeg);
            EXPECT_EQ(decode(*m).width, 96);
        }
    }
}

TEST_F(Video, RestRendersAndOddSizesRefuseH264ByField) {
    httplib::Client cli("127.0.0.1", srv->port());
    auto r = cli.Post("/api/v1/render", R"({"format":"h264"})", "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400);
    EXPECT_EQ(json::parse(r->body)["error"]["field"], "format");
    WsClient ws;
    ASSERT_TRUE(open(ws));
    ws.send(R"({"type":"resize","seq":2,"width":97})");
    auto e = ws.text("error");
    ASSERT_TRUE(e);
    EXPECT_EQ((*e)["error"]["field"], "width");
    EXPECT_EQ((*e)["seq"], 2);
}

TEST_F(Video, InfoNamesTheEncoderAndMetricsCountVideoBytes) {
    WsClient ws;
    ASSERT_TRUE(open(ws));
    ws.send(R"({"type":"stats"})");
    auto stats = ws.text("stats");
    ASSERT_TRUE(stats);
    EXPECT_EQ((*stats)["link"]["video_encoder"], codec::video::encoderChoice().name);
    EXPECT_GE((*stats)["link"]["video_units"].get<int>(), 1);
    EXPECT_TRUE((*stats)["socket"].contains("drain_kbps"));
    httplib::Client cli("127.0.0.1", srv->port());
    auto info = cli.Get("/api/v1/info");
    ASSERT_TRUE(info);
    const auto video = json::parse(info->body)["encoder"]["video"];
    EXPECT_EQ(video["h264"], codec::video::encoderChoice().name);
    EXPECT_EQ(video["hardware"], codec::video::encoderChoice().hardware);
    auto metrics = cli.Get("/metrics");
    ASSERT_TRUE(metrics);
    const std::string key = "bodhi_ws_sent_bytes_total{format=\"h264\"} ";
    const auto at = metrics->body.find(key);
    ASSERT_NE(at, std::string::npos);
    EXPECT_GT(std::stoull(metrics->body.substr(at + key.size())), 0u);
    EXPECT_NE(metrics->body.find("bodhi_encoded_total{encoder=\"libx264\"}"), std::string::npos);
}

TEST(FrameRateMeter, MeasuresTheRateFramesComeAtAndTakesAPauseForNoSlowStream) {
    using namespace std::chrono;
    server::FrameRateMeter m;
    EXPECT_EQ(m.fps(30.0), 30.0) << "planned until two frames were seen";
    steady_clock::time_point t{};
    for (int i = 0; i < 40; ++i, t += milliseconds(166)) m.frame(t);
    EXPECT_NEAR(m.fps(30.0), 6.0, 0.1);
    // Bursts at 30 a second with pauses of 3 s between them: a stream at 30 that pauses.
    server::FrameRateMeter bursts;
    for (int burst = 0; burst < 4; ++burst) {
        for (int i = 0; i < 30; ++i, t += milliseconds(33)) bursts.frame(t);
        t += seconds(3);
    }
    EXPECT_GT(bursts.fps(30.0), 20.0);
    EXPECT_LE(bursts.fps(30.0), 30.0);
    // Never above the planned rate, however fast frames come.
    server::FrameRateMeter fast;
    for (int i = 0; i < 20; ++i, t += milliseconds(5)) fast.frame(t);
    EXPECT_EQ(fast.fps(30.0), 30.0);
}

// A stream planned at 30 frames a second whose frames come at 6 (a renderer that cannot keep
// up): each frame may take a sixth of a second of the bitrate, so the stream carries about its
// bitrate. Coded at the planned rate's per-frame budget it carried a fifth of it.
TEST(VideoStreamRate, AStreamWhoseFramesComeSlowerThanPlannedStillCarriesItsBitrate) {
    using namespace std::chrono;
    server::VideoStream stream({"superfast", 1, 20, false, ""});
    const int w = 320, h = 192, kbps = 400, frames = 36;
    core::StageImage img;
    img.width = w;
    img.height = h;
    img.rgba8.resize(std::size_t(w) * h * 4);
    std::uint32_t rng = 12345;
    steady_clock::time_point t{};
    std::size_t bytes = 0;
    for (int f = 1; f <= frames; ++f, t += milliseconds(166)) {
        for (auto& b : img.rgba8) b = std::uint8_t((rng = rng * 1664525u + 1013904223u) >> 24);
        auto unit = stream.encode(img, std::uint64_t(f), 30.0, kbps, t);
        ASSERT_TRUE(unit);
        EXPECT_EQ(unit->bitrateKbps, kbps) << "the stream's bitrate, not the encoder's scaled one";
        if (f > 6) bytes += unit->bytes.size();  // past the IDR and the meter's first frames
    }
    const double seconds = (frames - 6) * 0.166;
    const double carriedKbps = double(bytes) * 8.0 / 1000.0 / seconds;
    RecordProperty("carried_kbps", std::to_string(carriedKbps));
    EXPECT_GE(carriedKbps, 0.6 * kbps);
    EXPECT_LE(carriedKbps, 1.3 * kbps);
}

namespace {
std::uint64_t metricValue(httplib::Client& cli, const std::string& name) {
    auto m = cli.Get("/metrics");
    if (!m) return 0;
    const auto at = m->body.find("\n" + name + " ");
    return at == std::string::npos ? 0 : std::stoull(m->body.substr(at + name.size() + 2));
}
}  // namespace

// The render loop tells the streams when the encode threads fall behind: a flood of REST PNG
// renders on one encode thread makes a watched H.264 stream re-open with its economy settings
// (bodhi_video_economy_switches_total), and once the flood ends it re-opens with its own.
TEST(VideoEconomy, AStreamEconomisesWhileTheEncodeThreadsAreBehindAndNotAfter) {
    auto c = testConfig();
    c.encodeThreads = 1;
    TestServer srv(c);
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    ws.send(R"({"type":"patch","seq":1,"width":96,"height":64,"format":"h264"})");
    ASSERT_TRUE(ws.frameFor(1));
    ws.send(R"({"type":"stream","fps":30})");
    httplib::Client cli("127.0.0.1", srv.port());
    std::atomic<bool> stop{false};
    std::vector<std::thread> flood;
    for (int i = 0; i < 6; ++i)
        flood.emplace_back([&, i] {
            httplib::Client rest("127.0.0.1", srv.port());
            rest.set_read_timeout(10, 0);
            for (int k = 0; !stop; ++k)
                rest.Post("/api/v1/render",
                          R"({"width": 1024, "height": 1024, "format": "png", "camera": {"fov_deg": )" +
                              std::to_string(30 + (i * 7 + k) % 40) + "}}",
                          "application/json");
        });
    const auto end = std::chrono::steady_clock::now() + 8s;
    std::uint64_t switches = 0;
    while (switches < 1 && std::chrono::steady_clock::now() < end) {
        ws.frame(200ms);
        switches = metricValue(cli, "bodhi_video_economy_switches_total");
    }
    stop = true;
    for (auto& t : flood) t.join();
    ASSERT_GE(switches, 1u) << "the stream never economised";
    while (switches < 2 && std::chrono::steady_clock::now() < end + 4s) {
        ws.frame(200ms);
        switches = metricValue(cli, "bodhi_video_economy_switches_total");
    }
    EXPECT_GE(switches, 2u) << "and back once the encoders caught up";
    EXPECT_EQ(metricValue(cli, "bodhi_video_encoders_behind"), 0u);
}
