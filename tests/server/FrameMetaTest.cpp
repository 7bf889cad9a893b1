// The REST headers and the binary frame header are two spellings of one FrameMeta: each fact
// both carry reads the same in both, and a timing listed once (kSharedTimings) reaches both.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "protocol/AutoQualityJson.h"
#include "protocol/Stream.h"
#include "server/FrameMeta.h"

namespace bodhi::server {
namespace {

std::map<std::string, std::string> headerMap(const FrameMeta& m) {
    std::map<std::string, std::string> out;
    for (const auto& [k, v] : restHeaders(m)) out[k] = v;
    return out;
}

/// The frame header as a client reads it: encoded to bytes and decoded again.
protocol::FrameHeader onTheWire(const FrameMeta& m) {
    const std::vector<std::uint8_t> payload{1, 2, 3};
    const auto msg = protocol::frameMessage(frameHeader(m), payload);
    const auto h = protocol::decodeFrameHeader(msg);
    EXPECT_TRUE(h.has_value());
    return h.value_or(protocol::FrameHeader{});
}

FrameMeta sample() {
    FrameMeta m;
    m.frameId = 4242;
    m.stage = core::Stage::Ssao;
    m.gpuMs = 1.25;
    m.readbackMs = 2.5;
    m.renderCpuMs = 3.75;
    m.encodeMs = 4.125;
    m.inputSeq = 17;
    m.width = 64;
    m.height = 32;
    return m;
}

std::string ms(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return buf;
}

TEST(FrameMeta, RestHeadersAndFrameHeaderCarryTheSameFacts) {
    const FrameMeta m = sample();
    auto rest = headerMap(m);
    const protocol::FrameHeader h = onTheWire(m);
    EXPECT_EQ(rest["X-Bodhi-Frame-Id"], std::to_string(h.frameId));
    EXPECT_EQ(h.frameId, m.frameId);
    EXPECT_EQ(rest["X-Bodhi-Stage"], core::stageName(h.stage));
    EXPECT_EQ(h.stage, m.stage);
    for (const auto& t : kSharedTimings) {
        SCOPED_TRACE(std::string(t.header));
        ASSERT_TRUE(rest.count(std::string(t.header)));
        EXPECT_EQ(rest[std::string(t.header)], ms(h.*t.field));
        EXPECT_FLOAT_EQ(h.*t.field, float(m.*t.meta));
    }
    EXPECT_EQ(h.inputSeq, 17u);
    EXPECT_EQ(h.width, 64u);
    EXPECT_EQ(h.height, 32u);
}

TEST(FrameMeta, EachSharedTimingChangesBothSerialisations) {
    for (const auto& t : kSharedTimings) {
        SCOPED_TRACE(std::string(t.header));
        FrameMeta a = sample(), b = sample();
        b.*t.meta += 10.0;
        EXPECT_NE(headerMap(a)[std::string(t.header)], headerMap(b)[std::string(t.header)]);
        EXPECT_NE(onTheWire(a).*t.field, onTheWire(b).*t.field);
        // Only its own field moves in the binary header.
        for (const auto& u : kSharedTimings) {
            if (u.field != t.field) {
                EXPECT_EQ(onTheWire(a).*u.field, onTheWire(b).*u.field);
            }
        }
    }
}

TEST(FrameMeta, ImageFramesAreKeysAndVideoUnitsSayWhatTheyAre) {
    FrameMeta m = sample();
    EXPECT_EQ(onTheWire(m).flags, protocol::kFrameKey);
    m.video = true;
    m.key = false;
    m.format = core::ImageFormat::H264;
    m.bitrateKbps = 3000;
    const auto h = onTheWire(m);
    EXPECT_EQ(h.flags, protocol::kFrameVideo);
    EXPECT_EQ(h.format, core::ImageFormat::H264);
    EXPECT_EQ(h.bitrateKbps, 3000u);
}

TEST(FrameMeta, RestOnlyFactsAreHeadersAndOptionalOnesAppearOnlyWhenSet) {
    FrameMeta m = sample();
    m.qualityMode = "auto";
    m.qualitySettings = "ssao_samples=8";
    m.predictedMs = 12.0;
    auto rest = headerMap(m);
    EXPECT_EQ(rest["X-Bodhi-Quality"], "auto");
    EXPECT_EQ(rest["X-Bodhi-Quality-Settings"], "ssao_samples=8");
    EXPECT_EQ(rest["X-Bodhi-Predicted-Ms"], "12.000");
    EXPECT_FALSE(rest.count("X-Bodhi-Quality-Note"));
    EXPECT_FALSE(rest.count("X-Bodhi-Quality-Measured-Size"));
    m.qualityNote = "uses default's entry";
    m.qualityMeasured = "64x32";
    rest = headerMap(m);
    EXPECT_EQ(rest["X-Bodhi-Quality-Note"], "uses default's entry");
    EXPECT_EQ(rest["X-Bodhi-Quality-Measured-Size"], "64x32");
}

TEST(FrameMeta, ARequestSaysWhetherQualityAutoChoseItsKnobsAndFromWhichSize) {
    const auto table = protocol::autoQualityTableFromJson(
        nlohmann::json::parse(R"([{"scene": "default", "width": 64, "height": 32,
                                   "quality": {"shadow_map_size": 512}}])"),
        "test");
    core::FrameDesc d;
    d.width = 64;
    d.height = 32;
    d.stages = {core::Stage::Depth};
    FrameMeta plain;
    plain.setRequest(d, table);
    EXPECT_EQ(plain.stage, core::Stage::Depth);
    EXPECT_EQ(plain.qualityMode, "request");
    EXPECT_EQ(plain.qualitySettings, core::describeQuality(d));
    EXPECT_TRUE(plain.qualityMeasured.empty());
    d.autoQuality = true;
    table.apply(d);
    FrameMeta automatic;
    automatic.setRequest(d, table);
    EXPECT_EQ(automatic.qualityMode, "auto");
    EXPECT_NE(automatic.qualitySettings.find("shadow_map_size=512"), std::string::npos);
    EXPECT_EQ(automatic.qualityMeasured, "64x32");
    EXPECT_TRUE(automatic.qualityNote.empty());  // the scene has its own entry
}

}  // namespace
}  // namespace bodhi::server
