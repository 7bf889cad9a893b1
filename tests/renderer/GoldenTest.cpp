// A golden image per stage of the default scene at 256x144, compared with a tolerance.
// Re-bless on purpose with: BODHI_BLESS=1 ctest -R Golden  (writes tests/golden/*.png).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "codec/ImageCodec.h"
#include "renderer/Renderer.h"

using namespace bodhi;

#ifndef BODHI_GOLDEN_DIR
#error BODHI_GOLDEN_DIR must name tests/golden
#endif

class Golden : public ::testing::TestWithParam<int> {};

TEST_P(Golden, DefaultSceneStageMatchesGolden) {
    static render::Renderer* renderer = [] {
        render::RendererOptions o;
        o.log = false;
        return new render::Renderer(o);
    }();
    auto stage = core::Stage(GetParam());
    core::FrameDesc d;
    d.width = 256;
    d.height = 144;
    d.stages = {stage};
    d.format = core::ImageFormat::Png;
    d.quality.shadowMapSize = 1024;  // llvmpipe: keep the test fast; the method is the same
    auto f = renderer->render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& img = f.stages[0];
    std::string path = std::string(BODHI_GOLDEN_DIR) + "/" + std::string(core::stageName(stage)) + ".png";
    if (std::getenv("BODHI_BLESS")) {
        codec::writeFile(path, codec::encodePng(img.rgba8, img.width, img.height));
        GTEST_SKIP() << "blessed " << path;
    }
    ASSERT_TRUE(std::filesystem::exists(path)) << path << " missing: run with BODHI_BLESS=1 once";
    auto golden = codec::decodePng(codec::readFile(path));
    ASSERT_EQ(golden.width, img.width);
    ASSERT_EQ(golden.height, img.height);
    // Tolerance: mean |diff| under 0.5 levels and under 0.5% of pixels off by more than 8 levels.
    // The renderer is deterministic on one driver; this is tight enough that a 15% albedo change on
    // the model alone fails (a looser bound once let exactly that through).
    double sum = 0;
    std::size_t big = 0;
    for (std::size_t i = 0; i < img.rgba8.size(); i += 4) {
        int m = 0;
        for (int c = 0; c < 3; ++c) {
            int dd = std::abs(int(img.rgba8[i + c]) - int(golden.rgba8[i + c]));
            sum += dd;
            m = std::max(m, dd);
        }
        big += m > 8;
    }
    std::size_t pixels = img.rgba8.size() / 4;
    EXPECT_LT(sum / (pixels * 3), 0.5) << core::stageName(stage);
    EXPECT_LT(double(big) / pixels, 0.005) << core::stageName(stage);
}

INSTANTIATE_TEST_SUITE_P(AllStages, Golden, ::testing::Range(0, int(core::kStageCount)),
                         [](const auto& p) { return std::string(core::kStageNames[p.param]); });
