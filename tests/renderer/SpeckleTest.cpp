// Speckles and shimmer of the default frame (issue 13, docs/accuracy.md "Speckles and shimmer").
//
// Isolated outliers. A pixel is an isolated outlier when its linear luminance lies outside the
// range of all 8 of its neighbours by more than kOutlierMargin (0.1, a tenth of white): darker than
// the darkest neighbour or brighter than the brightest. Measured against the neighbours' range, not
// their mean, so that edges, gradients and texture (where some neighbour is as dark or as bright as
// the pixel) never count, and a 1-pixel line (whose neighbours along the line match it) does not
// either; what remains is a feature of one sample that no neighbour shares, which at one sample a
// pixel is aliasing (a supersampled frame averages it away). Linear rather than sRGB luminance, so
// that the dark background's small differences, stretched by the sRGB curve, do not count. Before
// the fix the default frame at 495x360 (1024 shadow map) had 81 (60 dark).
//
// Shimmer (the distant ground's aliasing over a camera move) has no test yet: see docs/accuracy.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "renderer/Renderer.h"
#include "renderer/shaders/ShadingMath.h"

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

protocol::FrameDesc defaultDesc(int w, int h) {
    protocol::FrameDesc d;
    d.width = w;
    d.height = h;
    d.format = protocol::ImageFormat::Png;
    d.quality.shadowMapSize = 1024;  // llvmpipe: keep the test fast; the method is the same
    return d;
}

float srgbToLinear(std::uint8_t v) {
    float c = float(v) / 255.0f;
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

// Linear luminance of the final stage, w x h.
std::vector<float> luminanceOf(const protocol::StageImage& s) {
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

protocol::FrameImage renderFinal(protocol::FrameDesc d) {
    d.stages = {protocol::Stage::Final};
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
    // Target 0 (issue 13); 1 dark pixel remains at this size, in a brick gap beside the dragon's
    // silhouette whose neighbours the edge blur brightened after the clamp (docs/accuracy.md).
    EXPECT_LE(o.dark + o.bright, 1) << o.dark << " dark, " << o.bright << " bright";
}
