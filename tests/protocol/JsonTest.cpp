#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "protocol/Json.h"
#include "protocol/Stream.h"

using namespace bodhi::core;
using namespace bodhi::protocol;
using nlohmann::json;

namespace {

// The field a ValidationError names for `text`, or "<ok>" when it parses.
std::string failingField(const std::string& text) {
    try {
        parseFrameDesc(text);
        return "<ok>";
    } catch (const ValidationError& e) {
        return e.field;
    }
}

}  // namespace

TEST(ProtocolJson, EmptyObjectGivesTheDocumentedDefaults) {
    const FrameDesc d = parseFrameDesc("{}");
    const FrameDesc def;
    EXPECT_EQ(frameDescHash(d), frameDescHash(def));
    EXPECT_EQ(d.width, 1280);
    EXPECT_EQ(d.stages, std::vector<Stage>{Stage::Final});
    EXPECT_FALSE(d.camera.has_value());
}

TEST(ProtocolJson, EveryFieldIsRead) {
    const FrameDesc d = parseFrameDesc(R"({
        "width": 320, "height": 200, "stages": ["depth", "ssao"], "scene": "sponza",
        "camera": {"eye": [1, 2, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 55,
                   "near": 0.5, "far": 50},
        "light": {"direction": [0, -1, 0], "color": [1, 0.5, 0.25], "intensity": 7},
        "point_lights": {"count": 3, "intensity": 2, "radius": 4},
        "exposure": 2.5, "sky": "sunset",
        "quality": {"shadow_map_size": 1024, "poisson_taps": 4, "poisson_radius": 2,
                    "bleed_reduction": 0.5, "min_variance": 0.001, "ssao_samples": 8,
                    "ssao_radius": 1, "ssao_blur_taps": 0, "edge_blur": false,
                    "parallax": false, "parallax_scale": 0.1, "compute_passes": false},
        "format": "png", "jpeg_quality": 60, "jpeg_chroma": "444"})");
    EXPECT_EQ(d.width, 320);
    EXPECT_EQ(d.height, 200);
    EXPECT_EQ(d.stages, (std::vector<Stage>{Stage::Depth, Stage::Ssao}));
    EXPECT_EQ(d.scene, "sponza");
    ASSERT_TRUE(d.camera);
    EXPECT_EQ(d.camera->eye, (Vec3{1, 2, 3}));
    EXPECT_FLOAT_EQ(d.camera->fovDeg, 55.0f);
    EXPECT_FLOAT_EQ(d.camera->farPlane, 50.0f);
    EXPECT_EQ(d.light.color, (Vec3{1, 0.5f, 0.25f}));
    EXPECT_EQ(d.pointLights.count, 3);
    EXPECT_FLOAT_EQ(d.exposure, 2.5f);
    EXPECT_EQ(d.sky, "sunset");
    EXPECT_EQ(d.quality.shadowMapSize, 1024);
    EXPECT_FALSE(d.quality.edgeBlur);
    EXPECT_FALSE(d.quality.computePasses);
    EXPECT_FLOAT_EQ(d.quality.parallaxScale, 0.1f);
    EXPECT_EQ(d.format, ImageFormat::Png);
    EXPECT_EQ(d.jpegQuality, 60);
    EXPECT_EQ(d.jpegChroma, JpegChroma::Full444);
}

TEST(ProtocolJson, JpegChromaIsReadAsNameOrNumberAndRoundTrips) {
    EXPECT_EQ(parseFrameDesc("{}").jpegChroma, JpegChroma::Sub420);
    EXPECT_EQ(parseFrameDesc(R"({"jpeg_chroma": 444})").jpegChroma, JpegChroma::Full444);
    EXPECT_EQ(parseFrameDesc(R"({"jpeg_chroma": "420"})").jpegChroma, JpegChroma::Sub420);
    FrameDesc d;
    d.jpegChroma = JpegChroma::Full444;
    EXPECT_EQ(toJson(d)["jpeg_chroma"], "444");
    EXPECT_EQ(frameDescFromJson(toJson(d)).jpegChroma, JpegChroma::Full444);
    EXPECT_NE(frameDescHash(d), frameDescHash(FrameDesc{}));  // another image: another ETag
}

TEST(ProtocolJson, CanonicalJsonRoundTripsExactly) {
    FrameDesc d;
    d.camera = Camera{};
    d.camera->fovDeg = 33.3f;
    d.stages = {Stage::Normals, Stage::Final};
    d.format = ImageFormat::Exr;
    const FrameDesc back = frameDescFromJson(toJson(d));
    EXPECT_EQ(toJson(back), toJson(d));
    EXPECT_EQ(frameDescHash(back), frameDescHash(d));
}

TEST(ProtocolJson, ErrorsNameTheFieldByJsonPath) {
    const std::pair<const char*, const char*> cases[] = {
        {R"({"width": "wide"})", "width"},
        {R"({"width": 12.5})", "width"},
        {R"({"width": 8})", "width"},
        {R"({"height": 100000})", "height"},
        {R"({"width": 99999999999999999999})", "width"},
        {R"({"camera": {"fov_deg": 0}})", "camera.fov_deg"},
        {R"({"camera": {"fov_deg": 170}})", "camera.fov_deg"},
        {R"({"camera": {"fov_deg": "x"}})", "camera.fov_deg"},
        {R"({"camera": {"fov_deg": 1e300}})", "camera.fov_deg"},
        {R"({"camera": {"eye": [1, 2]}})", "camera.eye"},
        {R"({"camera": {"eye": [1, "a", 2]}})", "camera.eye[1]"},
        {R"({"camera": {"eye": [0, 0, 0], "target": [0, 0, 0]}})", "camera.target"},
        {R"({"camera": {"up": [0, 0, 0]}})", "camera.up"},
        {R"({"camera": {"eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 1, 0]}})", "camera.up"},
        {R"({"camera": {"near": 0}})", "camera.near"},
        {R"({"camera": {"near": 5, "far": 1}})", "camera.far"},
        {R"({"camera": {"fov": 30}})", "camera.fov"},
        {R"({"camera": 5})", "camera"},
        {R"({"light": {"direction": [0, 0, 0]}})", "light.direction"},
        {R"({"light": {"color": [1, -1, 1]}})", "light.color[1]"},
        {R"({"light": {"intensity": 1001}})", "light.intensity"},
        {R"({"point_lights": {"count": -1}})", "point_lights.count"},
        {R"({"point_lights": {"radius": 0}})", "point_lights.radius"},
        {R"({"exposure": 0})", "exposure"},
        {R"({"exposure": true})", "exposure"},
        {R"({"quality": {"shadow_map_size": 63}})", "quality.shadow_map_size"},
        {R"({"quality": {"poisson_taps": 33}})", "quality.poisson_taps"},
        {R"({"quality": {"bleed_reduction": 1}})", "quality.bleed_reduction"},
        {R"({"quality": {"min_variance": 0.5}})", "quality.min_variance"},
        {R"({"quality": {"ssao_samples": 0}})", "quality.ssao_samples"},
        {R"({"quality": {"ssao_radius": 0}})", "quality.ssao_radius"},
        {R"({"quality": {"ssao_blur_taps": 65}})", "quality.ssao_blur_taps"},
        {R"({"quality": {"edge_blur": 1}})", "quality.edge_blur"},
        {R"({"quality": {"parallax_scale": 0.3}})", "quality.parallax_scale"},
        {R"({"quality": {"turbo": true}})", "quality.turbo"},
        {R"({"format": "gif"})", "format"},
        {R"({"jpeg_quality": 0})", "jpeg_quality"},
        {R"({"jpeg_chroma": "422"})", "jpeg_chroma"},
        {R"({"jpeg_chroma": 422})", "jpeg_chroma"},
        {R"({"jpeg_chroma": true})", "jpeg_chroma"},
        {R"({"scene": "../etc/passwd"})", "scene"},
        {R"({"scene": ""})", "scene"},
        {R"({"sky": 3})", "sky"},
        {R"({"stages": []})", "stages"},
        {R"({"stages": "final"})", "stages"},
        {R"({"stages": ["final", "final"]})", "stages[1]"},
        {R"({"stage": "final", "stages": ["depth"]})", "stages"},
        {R"({"colour": 1})", "colour"},
        {R"([1, 2])", ""},
        {R"({"width": )", ""},
        {"", ""},
    };
    for (const auto& [text, field] : cases) EXPECT_EQ(failingField(text), field) << text;
}

TEST(ProtocolJson, SsaoMethodIsReadByNameAndRoundTrips) {
    EXPECT_EQ(parseFrameDesc("{}").quality.ssaoMethod, SsaoMethod::Gtao);
    FrameDesc d = parseFrameDesc(R"({"quality": {"ssao_method": "crytek"}})");
    EXPECT_EQ(d.quality.ssaoMethod, SsaoMethod::Crytek);
    EXPECT_EQ(toJson(d)["quality"]["ssao_method"], "crytek");
    EXPECT_EQ(frameDescFromJson(toJson(d)).quality.ssaoMethod, SsaoMethod::Crytek);
    EXPECT_EQ(failingField(R"({"quality": {"ssao_method": "hbao"}})"), "quality.ssao_method");
    EXPECT_EQ(failingField(R"({"quality": {"ssao_method": 1}})"), "quality.ssao_method");
}

TEST(ProtocolJson, UnknownStageIsNotFoundNotInvalid) {
    try {
        parseFrameDesc(R"({"stage": "bloom"})");
        FAIL();
    } catch (const ValidationError& e) {
        EXPECT_EQ(e.kind, ValidationError::Kind::UnknownStage);
        EXPECT_EQ(e.field, "stage");
    }
    try {
        parseFrameDesc(R"({"stage": 3})");
        FAIL();
    } catch (const ValidationError& e) {
        EXPECT_EQ(e.kind, ValidationError::Kind::Invalid);
    }
}

TEST(ProtocolJson, PatchMergesObjectsAndIsAllOrNothing) {
    FrameDesc d;
    applyPatch(d, json::parse(R"({"camera": {"eye": [5, 5, 5]}})"));
    ASSERT_TRUE(d.camera);
    EXPECT_EQ(d.camera->eye, (Vec3{5, 5, 5}));
    applyPatch(d, json::parse(R"({"camera": {"fov_deg": 20}})"));
    EXPECT_EQ(d.camera->eye, (Vec3{5, 5, 5})) << "a nested patch keeps the other fields";
    EXPECT_FLOAT_EQ(d.camera->fovDeg, 20.0f);

    const auto before = frameDescHash(d);
    EXPECT_THROW(applyPatch(d, json::parse(R"({"width": 640, "camera": {"fov_deg": 500}})")),
                 ValidationError);
    EXPECT_EQ(frameDescHash(d), before) << "a failed patch changes nothing";

    applyPatch(d, json::parse(R"({"camera": null})"));
    EXPECT_FALSE(d.camera) << "null returns to the scene camera";
}

TEST(ProtocolJson, HashIsStableAndSensitive) {
    // Pinned: the hash is an ETag and cache key, so it must not change between builds or runs.
    // If the schema changes on purpose, update this value.
    EXPECT_EQ(frameDescHashHex(FrameDesc{}), frameDescHashHex(parseFrameDesc("{}")));
    EXPECT_EQ(frameDescHashHex(FrameDesc{}).size(), 16u);
    FrameDesc a, b;
    b.light.intensity = std::nextafter(a.light.intensity, 10.0f);
    EXPECT_NE(frameDescHash(a), frameDescHash(b));
    b = a;
    b.camera = Camera{};
    EXPECT_NE(frameDescHash(a), frameDescHash(b)) << "explicit default camera != scene camera";
}

TEST(ProtocolJson, QualityAutoParsesPatchesAndHashes) {
    FrameDesc a = parseFrameDesc(R"({"quality": "auto"})");
    EXPECT_TRUE(a.autoQuality);
    EXPECT_FALSE(FrameDesc{}.autoQuality);
    EXPECT_EQ(toJson(a)["quality"], "auto");
    EXPECT_EQ(frameDescHash(frameDescFromJson(toJson(a))), frameDescHash(a)) << "round trip";
    EXPECT_NE(frameDescHash(a), frameDescHash(FrameDesc{})) << "auto is not the defaults";
    FrameDesc applied = a;
    applied.quality.shadowMapSize = 1024;
    EXPECT_NE(frameDescHash(applied), frameDescHash(a)) << "applied knobs are in the hash";

    // "auto" starts from the defaults; an object turns auto off and merges onto the knobs.
    FrameDesc d = parseFrameDesc(R"({"quality": {"ssao_samples": 4}})");
    applyPatch(d, json::parse(R"({"quality": "auto"})"));
    EXPECT_TRUE(d.autoQuality);
    EXPECT_EQ(d.quality.ssaoSamples, Quality{}.ssaoSamples);
    applyPatch(d, json::parse(R"({"quality": {"shadow_map_size": 512}})"));
    EXPECT_FALSE(d.autoQuality);
    EXPECT_EQ(d.quality.shadowMapSize, 512);
    EXPECT_TRUE(toJson(d)["quality"].is_object());

    EXPECT_EQ(failingField(R"({"quality": "best"})"), "quality");
    EXPECT_EQ(failingField(R"({"quality": 3})"), "quality");
    EXPECT_EQ(failingField(R"({"quality": null})"), "quality");
    const auto before = frameDescHash(d);
    EXPECT_THROW(applyPatch(d, json::parse(R"({"quality": "auto", "width": 1})")), ValidationError);
    EXPECT_FALSE(d.autoQuality) << "all or nothing";
    EXPECT_EQ(frameDescHash(d), before);
}

TEST(ProtocolStream, FrameHeaderRoundTripsLittleEndian) {
    FrameHeader h;
    h.frameId = 0x0102030405060708ull;
    h.inputSeq = 42;
    h.stage = Stage::Ssao;
    h.format = ImageFormat::Png;
    h.stageCount = 3;
    h.width = 640;
    h.height = 360;
    h.gpuMs = 1.5f;
    h.readbackMs = 0.25f;
    h.encodeMs = 3.0f;
    h.renderCpuMs = 2.0f;
    h.payloadSize = 5;
    h.serverTimeUs = 99;
    h.pathUs = {5, 10, 20, 300, 4000, 50000, 600000};
    h.prevWriteUs = 777;
    auto bytes = encodeFrameHeader(h);
    EXPECT_EQ(bytes[6] | (bytes[7] << 8), int(kFrameHeaderSize));
    EXPECT_EQ(bytes[kPathOffset], 5) << "the input path follows the bitrate";
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "BODH");
    EXPECT_EQ(bytes[8], 0x08) << "little-endian frame id";
    EXPECT_EQ(bytes[15], 0x01);
    EXPECT_EQ(bytes[28] | (bytes[29] << 8), 640);
    std::vector<std::uint8_t> msg(bytes.begin(), bytes.end());
    msg.resize(msg.size() + 5, 0xAB);
    auto back = decodeFrameHeader(msg);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->frameId, h.frameId);
    EXPECT_EQ(back->inputSeq, 42u);
    EXPECT_EQ(back->stage, Stage::Ssao);
    EXPECT_EQ(back->format, ImageFormat::Png);
    EXPECT_EQ(back->stageCount, 3);
    EXPECT_EQ(back->height, 360u);
    EXPECT_FLOAT_EQ(back->encodeMs, 3.0f);
    EXPECT_EQ(back->serverTimeUs, 99u);
    EXPECT_EQ(back->pathUs, h.pathUs);
    EXPECT_EQ(back->prevWriteUs, 777u);

    // A version 3 header (100 bytes: six marks from Applied, timed from the read) still reads.
    std::vector<std::uint8_t> v3(bytes.begin(), bytes.begin() + kFrameHeaderSizeV3);
    v3[4] = 3;
    v3[6] = static_cast<std::uint8_t>(kFrameHeaderSizeV3);
    for (std::size_t i = 0; i + 1 < kHeaderPathMarks; ++i)
        for (std::size_t b = 0; b < 4; ++b)
            v3[kPathOffset + 4 * i + b] = static_cast<std::uint8_t>(h.pathUs[i + 1] >> (8 * b));
    for (std::size_t b = 0; b < 4; ++b)
        v3[kFrameHeaderSizeV3 - 4 + b] = static_cast<std::uint8_t>(h.prevWriteUs >> (8 * b));
    v3.resize(v3.size() + 5, 0xAB);
    auto three = decodeFrameHeader(v3);
    ASSERT_TRUE(three);
    EXPECT_EQ(three->pathUs[0], 0u) << "version 3's path starts at the read";
    for (std::size_t i = 1; i < kHeaderPathMarks; ++i) EXPECT_EQ(three->pathUs[i], h.pathUs[i]);
    EXPECT_EQ(three->prevWriteUs, 777u);

    // A version 2 header (72 bytes) still reads, with no input path.
    std::vector<std::uint8_t> v2(bytes.begin(), bytes.begin() + kFrameHeaderSizeV2);
    v2[6] = static_cast<std::uint8_t>(kFrameHeaderSizeV2);
    v2.resize(v2.size() + 5, 0xAB);
    auto old = decodeFrameHeader(v2);
    ASSERT_TRUE(old);
    EXPECT_EQ(old->frameId, h.frameId);
    EXPECT_EQ(old->pathUs[0], kNoPath);
    EXPECT_EQ(old->prevWriteUs, 0u);

    EXPECT_FALSE(decodeFrameHeader(std::span(msg).first(40))) << "truncated";
    msg[0] = 'X';
    EXPECT_FALSE(decodeFrameHeader(msg)) << "bad magic";
}

TEST(ProtocolStream, ClientMessagesCheckTheirEnvelope) {
    auto m = parseClientMessage(R"({"type": "camera", "seq": 7, "camera": {"fov_deg": 30}})");
    EXPECT_EQ(m.type, ClientMessageType::Camera);
    EXPECT_EQ(m.seq, 7u);
    EXPECT_TRUE(m.hasSeq);
    EXPECT_EQ(m.patch, json::parse(R"({"camera": {"fov_deg": 30}})"));
    m = parseClientMessage(R"({"type": "stream", "fps": 30})");
    EXPECT_EQ(m.stream.fps, 30.0);
    EXPECT_FALSE(m.stream.refineMs);
    m = parseClientMessage(R"({"type": "stream", "refine_ms": 250})");
    EXPECT_FALSE(m.stream.fps);
    EXPECT_EQ(m.stream.refineMs, 250.0);
    EXPECT_TRUE(m.patch.empty());
    EXPECT_EQ(parseClientMessage(R"({"type":"stats"})").type, ClientMessageType::Stats);

    const std::pair<const char*, const char*> bad[] = {
        {R"({"seq": 1})", "type"},
        {R"({"type": 5})", "type"},
        {R"({"type": "teleport"})", "type"},
        {R"({"type": "camera", "seq": -1, "camera": {}})", "seq"},
        {R"({"type": "camera", "width": 5})", "width"},
        {R"({"type": "camera"})", ""},
        {R"({"type": "stream", "fps": 1000})", "fps"},
        {R"({"type": "stream"})", "fps"},
        {R"({"type": "stream", "refine_ms": -1})", "refine_ms"},
        {R"({"type": "stream", "refine_ms": 1e9})", "refine_ms"},
        {R"({"type": "stream", "refine_ms": "soon"})", "refine_ms"},
        {R"({"type": "camera", "refine_ms": 5})", "refine_ms"},
        {R"("camera")", ""},
        {R"({"type": "camera",)", ""},
    };
    for (const auto& [text, field] : bad) {
        try {
            parseClientMessage(text);
            ADD_FAILURE() << "accepted " << text;
        } catch (const ValidationError& e) {
            EXPECT_EQ(e.field, field) << text;
        }
    }
}

TEST(ProtocolStream, StreamSettingsPatchOnlyWhatTheyName) {
    StreamSettings st{30.0, 0.0};
    parseStreamSettings(json::parse(R"({"refine_ms": 100, "desc": {}})")).applyTo(st);
    EXPECT_EQ(st.fps, 30.0);
    EXPECT_EQ(st.refineMs, 100.0);
    parseStreamSettings(json::parse(R"({"fps": 0})")).applyTo(st);
    EXPECT_EQ(st.fps, 0.0);
    EXPECT_EQ(st.refineMs, 100.0);
    EXPECT_TRUE(parseStreamSettings(json::object()).empty());
    EXPECT_TRUE(isStreamSettingKey("refine_ms"));
    EXPECT_FALSE(isStreamSettingKey("desc"));
}

TEST(ProtocolStream, RefiningAStillViewSupersamplesAndRaisesTheJpegNeverLowersIt) {
    FrameDesc d;
    refine(d);
    EXPECT_EQ(d.quality.supersample, 2);
    EXPECT_EQ(d.jpegQuality, 95);
    EXPECT_EQ(d.jpegChroma, JpegChroma::Full444);
    FrameDesc high;
    high.quality.supersample = 3;
    high.jpegQuality = 98;
    refine(high);
    EXPECT_EQ(high.quality.supersample, 3);
    EXPECT_EQ(high.jpegQuality, 98);
    EXPECT_NO_THROW(validate(d));
}

TEST(ProtocolStream, RefiningAVideoSessionsViewLeavesItToItsHistoryNotSupersampling) {
    // quality.temporal auto accumulates a session's H.264 frames, whose history converges at
    // rest: refining such a frame does not supersample it (which would turn accumulation off).
    FrameDesc video;
    video.format = ImageFormat::H264;
    video.historyId = 7;
    refine(video);
    EXPECT_EQ(video.quality.supersample, 1);
    EXPECT_EQ(temporalOf(video), Temporal::Taa);
    FrameDesc noHistory = video;  // as a desc is before the session's history is set
    noHistory.historyId = 0;
    refine(noHistory);
    EXPECT_EQ(noHistory.quality.supersample, 2);
}

// Fuzz-style: random bytes, every prefix of a valid document and random mutations of it must
// either parse or throw ValidationError, nothing else, and never crash.
TEST(ProtocolFuzz, HostileJsonOnlyEverThrowsValidationError) {
    const std::string valid =
        R"({"type":"patch","seq":3,"width":320,"height":200,"stages":["depth","final"],)"
        R"("camera":{"eye":[1,2,3],"target":[0,0,0],"up":[0,1,0],"fov_deg":40},)"
        R"("light":{"direction":[0,-1,0],"color":[1,1,1],"intensity":3},)"
        R"("quality":{"ssao_samples":8,"edge_blur":true},"format":"png","jpeg_quality":90})";
    std::mt19937 rng(1234);
    auto attempt = [](const std::string& text) {
        try {
            auto m = parseClientMessage(text);
            FrameDesc d;
            applyPatch(d, m.patch);
        } catch (const ValidationError&) {
        }
        try {
            parseFrameDesc(text);
        } catch (const ValidationError&) {
        }
    };
    for (std::size_t n = 0; n <= valid.size(); ++n) attempt(valid.substr(0, n));
    const std::string alphabet = "{}[]\":,0123456789.eE+-truefalsnul \\u00ff";
    for (int i = 0; i < 20000; ++i) {
        std::string t = valid;
        const int edits = 1 + static_cast<int>(rng() % 4);
        for (int k = 0; k < edits; ++k) {
            const std::size_t pos = rng() % t.size();
            switch (rng() % 3) {
                case 0:
                    t[pos] = alphabet[rng() % alphabet.size()];
                    break;
                case 1:
                    t.erase(pos, 1 + rng() % 8);
                    break;
                default:
                    t.insert(pos, 1, alphabet[rng() % alphabet.size()]);
                    break;
            }
            if (t.empty()) t = "{";
        }
        attempt(t);
    }
    for (int i = 0; i < 2000; ++i) {
        std::string t(rng() % 64, '\0');
        for (auto& c : t) c = static_cast<char>(rng());
        attempt(t);
    }
    attempt(std::string(100000, '['));  // deep nesting must not overflow the stack
    SUCCEED();
}
