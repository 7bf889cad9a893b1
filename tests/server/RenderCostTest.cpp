// The render cost model (server/RenderCost.h) without a renderer: what it predicts before any
// frame, how measured frames move it, and what does not.
#include <gtest/gtest.h>

#include "server/RenderCost.h"

using namespace bodhi;
using server::RenderCostModel;

namespace {

core::FrameDesc small(int side) {
    core::FrameDesc d;
    d.width = d.height = side;
    d.pointLights.count = 0;
    d.quality.shadowMapSize = 64;
    d.quality.skyOcclusion = false;
    return d;
}

core::FrameImage frame(std::initializer_list<std::pair<const char*, double>> passes) {
    core::FrameImage f;
    for (const auto& [name, ms] : passes) {
        f.passes.push_back({name, ms});
        f.gpuTotalMs += ms;
    }
    return f;
}

}  // namespace

TEST(RenderCost, BeforeAnyFrameThePriorGrowsWithEveryKnobThatCosts) {
    RenderCostModel m;
    const core::FrameDesc d = small(256);
    const double base = m.predict(d).totalMs();
    EXPECT_GT(base, 0.0);
    auto more = [&](auto change) {
        core::FrameDesc e = d;
        change(e);
        return m.predict(e).totalMs();
    };
    EXPECT_GT(more([](auto& e) { e.width = e.height = 512; }), 3 * base);
    EXPECT_GT(more([](auto& e) { e.quality.supersample = 2; }), 3 * base);
    EXPECT_GT(more([](auto& e) { e.quality.shadowMapSize = 4096; }), base + 100);
    EXPECT_GT(more([](auto& e) { e.quality.skyOcclusion = true; }), base + 100);
    EXPECT_GT(more([](auto& e) { e.quality.ssaoSamples = 64; }), base);
    EXPECT_GT(more([](auto& e) { e.pointLights.count = 300; }), 2 * base);
    // EXR skips the GPU's JPEG pass, but its encoder costs more than TurboJPEG.
    core::FrameDesc exr = d;
    exr.format = core::ImageFormat::Exr;
    EXPECT_GT(m.predict(exr).encodeMs, 2 * m.predict(d).encodeMs);
}

TEST(RenderCost, AMeasuredPassReplacesItsPriorByTheMedianOfItsLastFrames) {
    RenderCostModel m;
    const core::FrameDesc d = small(256);
    for (int i = 0; i < 5; ++i) m.observe(d, frame({{"gbuffer", 40.0}}));
    const double at40 = m.predict(d).renderMs;
    for (int i = 0; i < 15; ++i) m.observe(d, frame({{"gbuffer", 80.0}}));
    const double at80 = m.predict(d).renderMs;
    // Only the gbuffer row moved, by what its measurement did.
    EXPECT_NEAR(at80 - at40, 40.0, 0.5);
    // One slow frame (a shader compile) does not move the median.
    m.observe(d, frame({{"gbuffer", 5000.0}}));
    EXPECT_NEAR(m.predict(d).renderMs, at80, 0.5);
    // Learnt per unit: four times the pixels costs about four times the per-pixel part.
    EXPECT_GT(m.predict(small(512)).renderMs, at80 + 2 * 80.0);
}

TEST(RenderCost, ARowNotYetMeasuredKeepsItsPriorAndOneMeasurementCalibratesIt) {
    RenderCostModel m;
    const core::FrameDesc d = small(256);
    const double prior = m.predict(d).renderMs;
    EXPECT_DOUBLE_EQ(m.scale("gbuffer"), 1.0);
    // One fast frame (a GPU's warm-up frame) is enough to predict the next from it.
    m.observe(d, frame({{"gbuffer", 0.01}}));
    EXPECT_LT(m.scale("gbuffer"), 1.0);
    EXPECT_LT(m.predict(d).renderMs, prior);
}

TEST(RenderCost, APassTheTableDoesNotKnowIsCountedFromItsFirstMeasurement) {
    RenderCostModel without, with;
    const core::FrameDesc d = small(256);
    for (int i = 0; i < 3; ++i) {
        without.observe(d, frame({{"gbuffer", 10.0}}));
        with.observe(d, frame({{"gbuffer", 10.0}, {"temporal_aa", 7.0}}));
    }
    EXPECT_NEAR(with.predict(d).renderMs - without.predict(d).renderMs, 7.0, 0.01);
    // A frame timed as a whole is not a pass.
    with.observe(d, frame({{"(frame)", 900.0}}));
    EXPECT_NEAR(with.predict(d).renderMs - without.predict(d).renderMs, 7.0, 0.01);
}

TEST(RenderCost, ReusedShadowMomentsAreNotCountedUntilTheLightMoves) {
    RenderCostModel m;
    core::FrameDesc d = small(256);
    d.quality.shadowMapSize = 4096;
    const double fresh = m.predict(d).renderMs;
    m.observe(d, frame({{"gbuffer", 10.0}}));
    const double reused = m.predict(d).renderMs;
    EXPECT_LT(reused, fresh - 100);  // the moments of this light are in the renderer
    d.light.direction = {0.1f, -1.0f, 0.0f};
    EXPECT_GT(m.predict(d).renderMs, reused + 100);
}
