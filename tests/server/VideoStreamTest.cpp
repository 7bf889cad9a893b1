#include <gtest/gtest.h>

#include <httplib.h>

#include <cmath>

#include "codec/Video.h"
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
