// Speckles and shimmer of the default frame (docs/accuracy.md "Speckles and shimmer").
//
// Isolated outliers. A pixel is an isolated outlier when its linear luminance lies outside the
// range of all 8 of its neighbours by more than kOutlierMargin (0.1, a tenth of white): darker than
// the darkest neighbour or brighter than the brightest. Measured against the neighbours' range, not
// their mean, so that edges, gradients and texture (where some neighbour is as dark or as bright as
// the pixel) never count, and a 1-pixel line (whose neighbours along the line match it) does not
// either; what remains is a feature of one sample that no neighbour shares, which at one sample a
// pixel is aliasing (a supersampled frame averages it away). Linear rather than sRGB luminance, so
// that the dark background's small differences, stretched by the sRGB curve, do not count.
//
// Shimmer. The camera slides sideways by about a tenth of a pixel a frame. Each frame is compared
// with the same frame rendered at twice the size and box-filtered down (4 samples a pixel, and a
// mip level finer): e_t = frame_t - supersampled_t. A filtered frame deviates from its
// supersampled version smoothly, so e_t barely changes between neighbouring camera positions;
// aliasing (a relief-mapping ray march or a normal-map texel won by a different pixel each frame)
// makes it jump. The flicker is the mean |e_t - e_{t-1}| of linear luminance on the distant
// ground (the farthest tenth of the covered pixels, where the bricks are far below a pixel). Not
// |frame_t - frame_{t-1}| alone: that also grows with legitimate sharpness (the supersampled frame
// changes more than a blurrier 1x one). The bound is 0.01 (measured values: docs/accuracy.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <glm/glm.hpp>

#include "accuracy/StressScenes.h"
#include "renderer/Renderer.h"
#include "renderer/gpu/ShadingMath.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;

namespace {

constexpr float kOutlierMargin = 0.1f;

render::Renderer& renderer() {
    static render::Renderer* r = [] {
        render::RendererOptions o;
        o.log = false;
        return new render::Renderer(o);
    }();
    return *r;
}

core::FrameDesc defaultDesc(int w, int h) {
    core::FrameDesc d;
    d.width = w;
    d.height = h;
    d.format = core::ImageFormat::Png;
    d.quality.shadowMapSize = 1024;  // llvmpipe: keep the test fast; the method is the same
    return d;
}

float srgbToLinear(std::uint8_t v) {
    return gpu::srgbToLinear(float(v) / 255.0f);
}

// Linear luminance of the final stage, w x h.
std::vector<float> luminanceOf(const core::StageImage& s) {
    std::vector<float> l(std::size_t(s.width) * s.height);
    for (std::size_t i = 0; i < l.size(); ++i) {
        const std::uint8_t* p = &s.rgba8[4 * i];
        l[i] =
            gpu::luminance(gpu::vec3{srgbToLinear(p[0]), srgbToLinear(p[1]), srgbToLinear(p[2])});
    }
    return l;
}

struct Outliers {
    int dark = 0, bright = 0;
};

Outliers isolatedOutliers(const std::vector<float>& l, int w, int h) {
    Outliers o;
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            float lo = 1e30f, hi = -1e30f;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    if (dx == 0 && dy == 0) continue;
                    float v = l[std::size_t(y + dy) * w + (x + dx)];
                    lo = std::min(lo, v);
                    hi = std::max(hi, v);
                }
            float c = l[std::size_t(y) * w + x];
            o.dark += c < lo - kOutlierMargin;
            o.bright += c > hi + kOutlierMargin;
        }
    return o;
}

core::FrameImage renderFinal(core::FrameDesc d) {
    d.stages = {core::Stage::Final};
    auto f = renderer().render(d);
    EXPECT_TRUE(f.ok()) << f.error;
    return f;
}

}  // namespace

TEST(Speckles, TheDefaultFrameHasNoIsolatedOutlierPixels) {
    const int w = 495, h = 360;  // the browser client's 990x720 at half size: the defect shows
    auto f = renderFinal(defaultDesc(w, h));
    ASSERT_TRUE(f.ok());
    auto o = isolatedOutliers(luminanceOf(f.stages[0]), w, h);
    EXPECT_EQ(o.dark, 0);
    EXPECT_EQ(o.bright, 0);
}

// The scenes built where the methods break (stacked slabs, thin poles, a grazing sun), each through
// its own camera and light as `bodhi quality` sweeps them, at the same size and bound.
TEST(Speckles, TheStressScenesHaveNoIsolatedOutlierPixels) {
    const auto dir = test::tempDir("speckle_stress");
    for (const auto& name : accuracy::stressSceneNames()) {
        const std::string path = (dir / (name + ".glb")).string();
        accuracy::writeStressScene(name, path);
        renderer().registerScene(name, path);
        core::FrameDesc d = accuracy::stressSceneCase(name, path, defaultDesc(495, 360)).desc;
        d.scene = name;
        auto f = renderFinal(d);
        ASSERT_TRUE(f.ok()) << name;
        auto o = isolatedOutliers(luminanceOf(f.stages[0]), d.width, d.height);
        std::printf("%s: %d dark, %d bright isolated outliers\n", name.c_str(), o.dark, o.bright);
        EXPECT_EQ(o.dark, 0) << name;
        EXPECT_EQ(o.bright, 0) << name;
    }
}

// With quality.parallax_fade on (off by default: it costs final SSIM against the path-traced
// truth, docs/accuracy.md). Measured 0.0141 with the fade off, 0.0056 on.
TEST(Shimmer, WithTheParallaxFadeASlowCameraMoveBarelyChangesTheDistantGround) {
    const int w = 320, h = 180, frames = 3;
    const float step = 0.0015f;  // view units a frame: ~0.1 pixel on the distant ground
    const core::Camera cam;  // FrameDesc's default view of the dragon
    const glm::vec3 eye(cam.eye[0], cam.eye[1], cam.eye[2]);
    const glm::vec3 target(cam.target[0], cam.target[1], cam.target[2]);
    const glm::vec3 side = glm::normalize(glm::cross(target - eye, glm::vec3(0, 1, 0)));
    std::vector<std::vector<float>> err;
    std::vector<float> depth;
    for (int i = 0; i < frames; ++i) {
        core::FrameDesc d = defaultDesc(w, h);
        d.quality.raster = core::Raster::Hardware;  // llvmpipe's (auto's) path; compute: CLI
        d.quality.parallaxFade = true;
        d.camera = cam;
        const glm::vec3 e = eye + side * (step * float(i)), t = target + side * (step * float(i));
        d.camera->eye = {e.x, e.y, e.z};
        d.camera->target = {t.x, t.y, t.z};
        d.stages = {core::Stage::Final, core::Stage::Depth};
        d.format = core::ImageFormat::Exr;
        auto f1 = renderer().render(d);
        ASSERT_TRUE(f1.ok()) << f1.error;
        if (i == 0) depth = f1.stages[1].rgba32f;
        auto one = luminanceOf(f1.stages[0]);
        d.stages = {core::Stage::Final};
        d.format = core::ImageFormat::Png;
        d.width = 2 * w;
        d.height = 2 * h;
        auto f2 = renderer().render(d);
        ASSERT_TRUE(f2.ok()) << f2.error;
        auto big = luminanceOf(f2.stages[0]);
        std::vector<float> e1(one.size());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t b = std::size_t(2 * y) * (2 * w) + 2 * x;
                const float ss =
                    0.25f * (big[b] + big[b + 1] + big[b + 2 * w] + big[b + 2 * w + 1]);
                e1[std::size_t(y) * w + x] = one[std::size_t(y) * w + x] - ss;
            }
        err.push_back(std::move(e1));
    }
    // The distant ground: the farthest tenth of the covered (non-sky) pixels of the first frame.
    std::vector<float> covered;
    for (std::size_t p = 0; p < std::size_t(w) * h; ++p)
        if (depth[4 * p] < 1.0f) covered.push_back(depth[4 * p]);
    ASSERT_GT(covered.size(), std::size_t(w) * h / 4);
    std::vector<float> sorted = covered;
    const std::size_t k = sorted.size() * 9 / 10;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(k), sorted.end());
    const float farDepth = sorted[k];
    double flicker = 0;
    std::size_t n = 0;
    for (std::size_t p = 0; p < std::size_t(w) * h; ++p) {
        const float z = depth[4 * p];
        if (!(z >= farDepth && z < 1.0f)) continue;
        ++n;
        for (int i = 1; i < frames; ++i) flicker += std::abs(err[i][p] - err[i - 1][p]);
    }
    flicker /= double(n * (frames - 1));
    std::printf("distant ground: %zu px, mean |e_t - e_t-1| %.5f\n", n, flicker);
    EXPECT_LT(flicker, 0.01);
}
