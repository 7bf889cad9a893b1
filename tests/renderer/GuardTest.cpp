// Where the methods are known to fail (docs/accuracy.md), measured: VSM light bleeding under stacked
// occluders, SSAO halos at depth discontinuities and self-occlusion on flat surfaces.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "renderer/Renderer.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using core::Stage;

namespace {

using test::makeRenderer;

core::FrameDesc view(glm::vec3 eye, glm::vec3 target, int w, int h) {
    auto d = test::cameraDesc(eye, target, w, h);
    d.pointLights.count = 0;  // the guards study the sun's shadow and the AO alone
    return d;
}

struct BleedStats {
    double meanVisibility = 0;
    int pixels = 0;
};

// Ground pixels under the big lower occluder, in the strip around the small upper occluder's
// shadow edge: truly in full shadow (the lower occluder covers them), but the filter mixes the two
// occluder depths there, so Chebyshev's bound lets light through: light bleeding.
BleedStats stackedOccluderBleeding(render::Renderer& r, float bleedReduction,
                                   core::ShadowFilter filter = core::ShadowFilter::Vsm) {
    auto d = view({4.5f, 0.2f, 0.0f}, {0, 0.1f, 0}, 240, 144);
    d.quality.shadowFilter = filter;
    d.light.direction = {0, -1, 0};
    d.quality.shadowMapSize = 1024;
    d.quality.bleedReduction = bleedReduction;
    d.quality.poissonRadius = 6.0f;  // a soft filter: its footprint straddles both occluders
    d.stages = {Stage::Depth, Stage::Shadow};
    auto f = r.render(d);
    EXPECT_TRUE(f.ok()) << f.error;
    const auto& depth = test::stageOf(f, Stage::Depth);
    const auto& sh = test::stageOf(f, Stage::Shadow);
    BleedStats s;
    for (int y = 0; y < d.height; ++y)
        for (int x = 0; x < d.width; ++x) {
            if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
            glm::vec3 p = test::worldAt(d, depth, x, y);
            bool ground = std::abs(p.y) < 0.01f;
            bool underLower = std::abs(p.x) < 1.3f && std::abs(p.z) < 1.3f;
            float edge = std::max(std::abs(p.x), std::abs(p.z));
            bool nearUpperEdge = edge > 0.35f && edge < 0.65f;
            if (ground && underLower && nearUpperEdge) {
                s.meanVisibility += test::rawAt(sh, x, y, 0);
                ++s.pixels;
            }
        }
    if (s.pixels) s.meanVisibility /= s.pixels;
    return s;
}

}  // namespace

TEST(VsmGuard, StackedOccluderBleedingStaysUnderBoundAndTheKnobReducesIt) {
    auto dir = test::tempDir("bleed");
    // Upper occluder 1x1 at y = 2, lower 3x3 at y = 0.5, receiver at y = 0 (Lauritzen's case).
    auto r = makeRenderer(dir, {test::quad(1, 2.0f, {-0.5f, -0.5f}, {0.5f, 0.5f}),
                                test::quad(1, 0.5f, {-1.5f, -1.5f}, {1.5f, 1.5f}),
                                test::quad(1, 0.0f, {-5, -5}, {5, 5})});
    auto without = stackedOccluderBleeding(r, 0.0f);
    auto with = stackedOccluderBleeding(r, core::Quality{}.bleedReduction);
    std::printf("umbra pixels %d: mean visibility %.4f without reduction, %.4f with %.2f\n", with.pixels,
                without.meanVisibility, with.meanVisibility, core::Quality{}.bleedReduction);
    ASSERT_GT(with.pixels, 100);
    // The method's known failure is real here (visible bleeding without the reduction)...
    EXPECT_GT(without.meanVisibility, 0.03);
    // ...and the stated bound (docs/stages.md) holds at the default reduction: mean visibility in
    // true umbra under 0.03, at least 3x less than without it.
    EXPECT_LT(with.meanVisibility, 0.03) << "bleeding " << with.meanVisibility;
    EXPECT_LT(with.meanVisibility * 3, without.meanVisibility);
}

TEST(EvsmGuard, StackedOccludersThatBleedUnderVsmStayDarkUnderEvsm) {
    auto dir = test::tempDir("bleed_evsm");
    auto r = makeRenderer(dir, {test::quad(1, 2.0f, {-0.5f, -0.5f}, {0.5f, 0.5f}),
                                test::quad(1, 0.5f, {-1.5f, -1.5f}, {1.5f, 1.5f}),
                                test::quad(1, 0.0f, {-5, -5}, {5, 5})});
    // Without any bleeding reduction, so that only the filter's own bound is compared.
    auto vsm = stackedOccluderBleeding(r, 0.0f, core::ShadowFilter::Vsm);
    auto evsm = stackedOccluderBleeding(r, 0.0f, core::ShadowFilter::Evsm);
    std::printf("umbra pixels %d: mean visibility VSM %.4f, EVSM %.4f (no reduction)\n",
                evsm.pixels, vsm.meanVisibility, evsm.meanVisibility);
    ASSERT_GT(evsm.pixels, 100);
    EXPECT_GT(vsm.meanVisibility, 0.03);  // VSM's failure, as in the guard above
    EXPECT_LT(evsm.meanVisibility, 0.01) << "EVSM bleeding " << evsm.meanVisibility;
    // And at the default reduction EVSM is no worse than VSM's stated bound.
    const float reduction = core::Quality{}.bleedReduction;
    auto evsmDefault = stackedOccluderBleeding(r, reduction, core::ShadowFilter::Evsm);
    EXPECT_LT(evsmDefault.meanVisibility, 0.01);
}

TEST(SsaoGuard, NoHaloOnADistantWallAroundANearPlane) {
    auto dir = test::tempDir("halo");
    // A small plane 2 units in front of the camera, a wall 10 units away.
    auto r = makeRenderer(dir, {test::quad(2, -2.0f, {-0.3f, -0.3f}, {0.3f, 0.3f}),
                                test::quad(2, -10.0f, {-30, -30}, {30, 30})});
    auto d = view({0, 0, 0}, {0, 0, -1}, 128, 128);
    d.quality.ssaoRadius = 0.5f;
    d.stages = {Stage::Depth, Stage::Ssao};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& depth = test::stageOf(f, Stage::Depth);
    const auto& ao = test::stageOf(f, Stage::Ssao);
    double ringSum = 0, flatSum = 0;
    int ring = 0, flat = 0;
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x) {
            if (test::rawAt(depth, x, y, 1) < 5.0f) continue;  // wall pixels only
            // Distance (in pixels) to the plane's silhouette: look for a near pixel close by.
            bool nearEdge = false;
            for (int dy = -6; dy <= 6 && !nearEdge; ++dy)
                for (int dx = -6; dx <= 6 && !nearEdge; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= 128 || yy >= 128) continue;
                    nearEdge = test::rawAt(depth, xx, yy, 1) < 5.0f;
                }
            float v = test::rawAt(ao, x, y, 0);
            if (nearEdge) ringSum += v, ++ring;
            else flatSum += v, ++flat;
        }
    std::printf("wall AO: %.4f within 6 px of the near plane (%d px), %.4f elsewhere (%d px)\n", ringSum / ring,
                ring, flatSum / flat, flat);
    ASSERT_GT(ring, 100);
    ASSERT_GT(flat, 1000);
    EXPECT_GT(ringSum / ring, 0.97) << "halo around the near plane";
    EXPECT_GT(flatSum / flat, 0.98) << "self-occlusion on a flat wall";
}

TEST(SsaoGuard, ACreaseIsOccluded) {
    // The positive case, so the halo test cannot pass by SSAO doing nothing: where a wall meets the
    // floor, AO must darken.
    auto dir = test::tempDir("crease");
    auto r = makeRenderer(dir, {test::quad(1, 0.0f, {-5, -5}, {5, 5}), test::quad(2, -2.0f, {-5, 0}, {5, 5})});
    auto d = view({0, 1.0f, 1.5f}, {0, 0.3f, -2.0f}, 128, 96);
    d.quality.ssaoRadius = 0.5f;
    d.stages = {Stage::Depth, Stage::Ssao};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& depth = test::stageOf(f, Stage::Depth);
    const auto& ao = test::stageOf(f, Stage::Ssao);
    double crease = 0, open = 0;
    int nc = 0, no = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 128; ++x) {
            if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
            glm::vec3 p = test::worldAt(d, depth, x, y);
            if (p.y < 0.1f && p.z < -1.85f) crease += test::rawAt(ao, x, y, 0), ++nc;
            if (p.y < 0.01f && p.z > -1.0f) open += test::rawAt(ao, x, y, 0), ++no;
        }
    std::printf("AO: crease %.4f (%d px), open floor %.4f (%d px)\n", crease / nc, nc, open / no, no);
    ASSERT_GT(nc, 20);
    ASSERT_GT(no, 200);
    EXPECT_LT(crease / nc, 0.85);
    EXPECT_GT(open / no, 0.97);
}
