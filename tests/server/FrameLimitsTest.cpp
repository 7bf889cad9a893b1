// FrameLimits alone, without a server: what a desc must pass before it is rendered, and
// quality=auto applied once there, for REST renders and sessions alike.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "protocol/AutoQualityJson.h"
#include "protocol/Json.h"
#include "server/FrameLimits.h"
#include "server/Http.h"

namespace bodhi::server {
namespace {

struct Fixture {
    ServerConfig config;
    core::RendererInfo info;
    core::AutoQualityTable table = protocol::autoQualityTableFromJson(
        nlohmann::json::parse(
            R"([{"scene": "default", "quality": {"shadow_map_size": 512}, "jpeg_quality": 77}])"),
        "test");
    RenderCostModel cost;
    Fixture() {
        config.maxSize = 256;
        info.scenes = {"default", "hall"};
        info.skies = {"default", "noon"};
    }
    FrameLimits limits() const { return {config, info, table, cost}; }
};

int statusOf(const FrameLimits& l, const core::FrameDesc& d, std::string* code = nullptr) {
    try {
        l.admit(d);
        return 200;
    } catch (const ApiError& e) {
        if (code) *code = e.code;
        return e.status;
    }
}

TEST(FrameLimits, RefusesSizesOverTheServerAndTheRenderersSide) {
    Fixture f;
    core::FrameDesc d;
    d.width = 256;
    d.height = 128;
    EXPECT_EQ(statusOf(f.limits(), d), 200);
    d.width = 257;
    EXPECT_EQ(statusOf(f.limits(), d), 413);
    d.width = 128;
    d.quality.supersample = 3;  // renders at 384
    EXPECT_EQ(statusOf(f.limits(), d), 413);
    f.info.maxImageSide = 100;  // the renderer's bound is the lower one now
    d.quality.supersample = 1;
    EXPECT_EQ(statusOf(f.limits(), d), 413);
}

TEST(FrameLimits, RefusesScenesAndSkiesTheRendererDoesNotKnow) {
    Fixture f;
    core::FrameDesc d;
    d.width = d.height = 64;
    d.scene = "hall";
    EXPECT_EQ(statusOf(f.limits(), d), 200);
    std::string code;
    d.scene = "attic";
    EXPECT_EQ(statusOf(f.limits(), d, &code), 404);
    EXPECT_EQ(code, "unknown_scene");
    d.scene = "default";
    d.sky = "dusk";
    EXPECT_EQ(statusOf(f.limits(), d, &code), 404);
    EXPECT_EQ(code, "unknown_sky");
}

TEST(FrameLimits, AppliesQualityAutoOnceAndLeavesOtherDescsAlone) {
    Fixture f;
    core::FrameDesc d;
    d.width = d.height = 64;
    const core::FrameDesc plain = f.limits().admit(d);
    EXPECT_EQ(plain.jpegQuality, d.jpegQuality);
    EXPECT_EQ(plain.quality.shadowMapSize, d.quality.shadowMapSize);
    d.autoQuality = true;
    const core::FrameDesc applied = f.limits().admit(d);
    EXPECT_TRUE(applied.autoQuality);
    EXPECT_EQ(applied.quality.shadowMapSize, 512);
    EXPECT_EQ(applied.jpegQuality, 77);
    // Admitting an admitted desc changes nothing (a session's refinement is admitted again).
    const core::FrameDesc again = f.limits().admit(applied);
    EXPECT_EQ(protocol::frameDescHash(again), protocol::frameDescHash(applied));
}

TEST(FrameLimits, QualityAutoWithoutATableIsUnavailable) {
    Fixture f;
    f.table = core::AutoQualityTable{};
    core::FrameDesc d;
    d.width = d.height = 64;
    d.autoQuality = true;
    std::string code;
    EXPECT_EQ(statusOf(f.limits(), d, &code), 503);
    EXPECT_EQ(code, "auto_quality_unavailable");
}

TEST(FrameLimits, RefusesAFramePredictedOverTheRenderBudget) {
    Fixture f;
    f.config.maxRenderMs = 0.001;
    core::FrameDesc d;
    d.width = d.height = 64;
    std::string code;
    EXPECT_EQ(statusOf(f.limits(), d, &code), 413);
    EXPECT_EQ(code, "too_costly");
}

}  // namespace
}  // namespace bodhi::server
