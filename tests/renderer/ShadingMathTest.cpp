// CPU checks of the shading maths the GPU runs (renderer/gpu/ShadingMath.h is compiled both as
// GLSL and as this C++), and of the sample kernels uploaded with every frame.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <initializer_list>
#include <limits>

#include "renderer/EnvBrdf.h"
#include "renderer/FrameSetup.h"
#include "renderer/gpu/ShadingMath.h"
#include "renderer/scene/Environment.h"

using namespace bodhi;
using gpu::vec2;
using gpu::vec3;

TEST(Chebyshev, MatchesHandValues) {
    // mean 0.5, E[x^2] = 0.26 -> variance 0.01; t = 0.6 -> p = 0.01 / (0.01 + 0.01) = 0.5
    EXPECT_NEAR(gpu::chebyshevUpperBound(vec2(0.5f, 0.26f), 0.6f, 0.0f, 0.0f), 0.5f, 1e-5f);
    // t = 0.7 -> 0.01 / (0.01 + 0.04) = 0.2
    EXPECT_NEAR(gpu::chebyshevUpperBound(vec2(0.5f, 0.26f), 0.7f, 0.0f, 0.0f), 0.2f, 1e-5f);
    // In front of the mean: fully lit whatever the variance.
    EXPECT_EQ(gpu::chebyshevUpperBound(vec2(0.5f, 0.26f), 0.4f, 0.0f, 0.0f), 1.0f);
    // Light-bleeding reduction maps [bleed, 1] to [0, 1]: 0.5 -> (0.5 - 0.3) / 0.7
    EXPECT_NEAR(gpu::chebyshevUpperBound(vec2(0.5f, 0.26f), 0.6f, 0.0f, 0.3f), 0.2f / 0.7f, 1e-5f);
    EXPECT_EQ(gpu::chebyshevUpperBound(vec2(0.5f, 0.26f), 0.7f, 0.0f, 0.3f), 0.0f);
}

TEST(Chebyshev, MinVarianceClampKeepsAFlatSurfaceLit) {
    // A flat receiver is its own occluder: variance 0 and t a rounding step behind the mean.
    // Without the clamp p collapses to 0 (acne); with the default clamp it stays lit.
    float mean = 0.5f, t = 0.5f + 1e-4f;
    vec2 m(mean, mean * mean);
    EXPECT_LT(gpu::chebyshevUpperBound(m, t, 0.0f, 0.0f), 0.01f);
    EXPECT_GT(gpu::chebyshevUpperBound(m, t, core::Quality{}.minVariance, 0.0f), 0.6f);
}

// The shadow filters as the GPU runs them: the moments of each texel of a filter footprint
// (shadowMomentsFromDepth), averaged as the Poisson taps average them, then shadowVisibility.
constexpr float kVsm = 0.0f, kEvsm = 1.0f;
float footprintVisibility(std::initializer_list<float> texelDepths, float t, float filter,
                          const core::Quality& q = {}) {
    gpu::vec4 m(0.0f);
    for (float d : texelDepths)
        m += gpu::shadowMomentsFromDepth(d, 0.0f, 0.0f, filter, q.evsmExponent);
    m /= float(texelDepths.size());
    return gpu::shadowVisibility(m, t, q.minVariance, q.bleedReduction, filter, q.evsmExponent);
}

TEST(ShadowFilter, StackedOccludersBleedLightThroughVsmButNotEvsm) {
    // Half the footprint sees an occluder near the light (0.1), half a second one far below it
    // (0.8); the receiver at 0.85 is behind both: truly dark. VSM's variance spans the gap
    // between the occluders, so Chebyshev's bound leaves light through even after the default
    // bleeding reduction; EVSM's exponential warp makes the near occluder's moments vanish.
    const float truth = 0.0f;
    const float vsm = footprintVisibility({0.1f, 0.8f}, 0.85f, kVsm);
    const float evsm = footprintVisibility({0.1f, 0.8f}, 0.85f, kEvsm);
    EXPECT_GT(vsm - truth, 0.1f) << "VSM was expected to bleed here";
    EXPECT_LT(evsm - truth, 0.01f);
}

TEST(ShadowFilter, EvsmLeavesNoLightInADeepUmbraWithoutBleedingReduction) {
    // One occluder far above the receiver, no bleeding reduction: only the min-variance floor
    // can leave light. Carried into the warp at the receiver's depth it would leave ~0.11.
    core::Quality q;
    q.bleedReduction = 0.0f;
    EXPECT_LT(footprintVisibility({0.2f}, 0.85f, kVsm, q), 0.001f);
    EXPECT_LT(footprintVisibility({0.2f}, 0.85f, kEvsm, q), 0.001f);
    EXPECT_LT(footprintVisibility({0.1f, 0.8f}, 0.85f, kEvsm, q), 0.01f);
    EXPECT_GT(footprintVisibility({0.1f, 0.8f}, 0.85f, kVsm, q), 0.3f);  // VSM's bleeding
}

TEST(ShadowFilter, BothFiltersKeepAPenumbraAndTheLitSideOfAnOccluder) {
    // Half the footprint is an occluder at 0.3, half the receiver itself at 0.85: a penumbra of
    // true visibility 0.5. One-sided Chebyshev gives 0.5 exactly for both filters (for EVSM in
    // each warp, the receiver's own texels equal t), then the bleeding reduction maps it.
    const core::Quality q;
    const float expected = (0.5f - q.bleedReduction) / (1.0f - q.bleedReduction);
    EXPECT_NEAR(footprintVisibility({0.3f, 0.85f}, 0.85f, kVsm), expected, 0.02f);
    EXPECT_NEAR(footprintVisibility({0.3f, 0.85f}, 0.85f, kEvsm), expected, 0.02f);
    // In front of every occluder: lit.
    EXPECT_EQ(footprintVisibility({0.3f, 0.85f}, 0.2f, kEvsm), 1.0f);
    // A flat receiver a rounding step behind its own moments stays lit (no acne): the
    // min-variance clamp carried through the warp.
    EXPECT_GT(footprintVisibility({0.5f}, 0.5f + 1e-4f, kEvsm), 0.6f);
    EXPECT_GT(footprintVisibility({0.95f}, 0.95f + 1e-4f, kEvsm), 0.6f);
}

TEST(ShadowFilter, EvsmMomentsAndVisibilityStayFiniteAtExtremeDepthsSlopesAndExponents) {
    // exp(c x) overflows fp32 past x c = 88.7: depths outside [0, 1], infinite slopes (a
    // silhouette's derivative), the largest exponent, 32 maximal taps summed as shadow.glsl sums
    // them, and t far outside the range must all give finite moments and a visibility in [0, 1].
    const float inf = std::numeric_limits<float>::infinity();
    const float depths[] = {-inf, -1e30f, -1.0f, 0.0f, 1e-7f, 0.5f, 1.0f, 2.0f, 1e30f, inf};
    const float slopes[] = {0.0f, 1e-3f, 1.0f, 1e10f, 1e30f, inf};
    const float exponents[] = {1.0f, 5.0f, 40.0f, 42.0f, 1e6f};
    int checked = 0;
    for (float c : exponents)
        for (float d : depths)
            for (float slope : slopes) {
                gpu::vec4 m = gpu::shadowMomentsFromDepth(d, slope, -slope, kEvsm, c);
                gpu::vec4 sum = m * 32.0f;  // 32 taps of the same texel, summed
                for (int i = 0; i < 4; ++i) {
                    ASSERT_TRUE(std::isfinite(m[i])) << d << " " << slope << " " << c;
                    ASSERT_TRUE(std::isfinite(sum[i])) << d << " " << slope << " " << c;
                }
                for (float t : depths)
                    for (float minVariance : {0.0f, 2e-5f, 0.01f})
                        for (float bleed : {0.0f, 0.99f}) {
                            float v =
                                gpu::shadowVisibility(sum / 32.0f, t, minVariance, bleed, kEvsm, c);
                            ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f)
                                << "d " << d << " slope " << slope << " c " << c << " t " << t;
                            ++checked;
                        }
            }
    EXPECT_EQ(checked, 5 * 10 * 6 * 10 * 3 * 2);
}

TEST(Poisson, AllTapsInsideUnitDiskAndWellSpread) {
    const auto& d = render::poissonDisk();
    for (auto p : d) EXPECT_LE(glm::length(p), 1.0f);
    // Best-candidate sampling: the first 12 taps keep a minimum spacing (no clumps).
    float minDist = 10;
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < i; ++j) minDist = std::min(minDist, glm::length(d[i] - d[j]));
    EXPECT_GT(minDist, 0.25f);
}

TEST(SsaoKernel, InsideUnitHemisphereAndDeterministic) {
    auto k = render::ssaoKernel(10);
    ASSERT_EQ(k.size(), 10u);
    for (auto s : k) {
        EXPECT_LE(glm::length(s), 1.0f + 1e-6f);
        EXPECT_GE(s.z, 0.0f);
    }
    EXPECT_EQ(render::ssaoKernel(10), k);
}

TEST(CookTorrance, FiniteAndNonNegativeOverRoughnessAndGrazingSweep) {
    vec3 n(0, 0, 1);
    int checked = 0;
    for (float rough : {0.0f, 1e-6f, 1e-3f, 0.01f, 0.045f, 0.1f, 0.5f, 1.0f})
        for (float thetaV = 0.0f; thetaV <= 90.0f; thetaV += 7.5f)
            for (float thetaL = 0.0f; thetaL <= 90.0f; thetaL += 7.5f)
                for (float phi : {0.0f, 90.0f, 180.0f}) {
                    float tv = glm::radians(thetaV), tl = glm::radians(thetaL),
                          ph = glm::radians(phi);
                    vec3 v(std::sin(tv), 0, std::cos(tv));
                    vec3 l(std::sin(tl) * std::cos(ph), std::sin(tl) * std::sin(ph), std::cos(tl));
                    vec3 s = gpu::cookTorrance(n, v, l, rough, vec3(0.04f));
                    for (int c = 0; c < 3; ++c) {
                        ASSERT_TRUE(std::isfinite(s[c])) << rough << " " << thetaV << " " << thetaL;
                        ASSERT_GE(s[c], 0.0f);
                        ASSERT_LE(s[c], gpu::kHalfMax);
                    }
                    ++checked;
                }
    EXPECT_GT(checked, 500);
}

TEST(CookTorrance, MirrorPeakIsClampedToHalfMaxNotInfinite) {
    vec3 n(0, 0, 1);
    vec3 s = gpu::cookTorrance(n, n, n, 0.0f, vec3(1.0f));
    EXPECT_TRUE(std::isfinite(s.x));
    EXPECT_GT(s.x, 10.0f);  // a real peak, not a zeroed-out guard
    // Sun radiance times the peak is also guarded in the shader by scrub(); here: no overflow.
    EXPECT_LE(s.x, gpu::kHalfMax);
}

TEST(Ggx, NormalisedOverTheHemisphere) {
    // integral of D(h) (n.h) dw_h = 1 for a normalised NDF; GGX's long tail needs the fine steps.
    for (float m : {0.1f, 0.2f, 0.5f, 1.0f}) {
        double sum = 0;
        const int N = 20000;
        for (int i = 0; i < N; ++i) {
            double th = (i + 0.5) / N * 1.5707963;
            double c = std::cos(th);
            sum += gpu::ggxD(float(c), m) * c * std::sin(th) * (1.5707963 / N) * 6.2831853;
        }
        EXPECT_NEAR(sum, 1.0, 0.01) << m;
    }
}

TEST(Parallax, OffsetStaysBoundedUpTo89Degrees) {
    const float scale = core::Quality{}.parallaxScale;
    float bound = scale / gpu::kMinParallaxViewZ;
    for (float deg = 0; deg <= 89.0f; deg += 1.0f) {
        float t = glm::radians(deg);
        vec3 v(std::sin(t), 0, std::cos(t));
        vec2 uv = gpu::parallaxRayUv(v, scale);
        ASSERT_TRUE(std::isfinite(uv.x));
        ASSERT_LE(glm::length(uv), bound + 1e-6f) << deg;
    }
    // And the naive h * V.xy / V.z it replaces would have run away at 89 degrees:
    float t = glm::radians(89.0f);
    EXPECT_GT(std::sin(t) / std::cos(t) * scale, 10 * bound);
}

TEST(PointLight, FalloffReachesZeroAtRange) {
    EXPECT_EQ(gpu::pointLightFalloff(2.0f, 2.0f), 0.0f);
    EXPECT_GT(gpu::pointLightFalloff(0.5f, 2.0f), gpu::pointLightFalloff(1.0f, 2.0f));
    EXPECT_TRUE(std::isfinite(gpu::pointLightFalloff(0.0f, 2.0f)));
}

// Only a frame that joins a history reads its textures sharper: by kAccumulatedTextureLodBias,
// plus log2(render_scale) when upscaled; a temporal frame of its own and a plain one at their level.
TEST(FrameSetup, TheTextureLodBiasIsAnAccumulatedFramesAlone) {
    scene::Bounds b;
    b.add({-1, 0, -1});
    b.add({1, 1, 1});
    core::FrameDesc d;
    EXPECT_EQ(render::makeFrameSetup(d, b, b, {}, 1024, glm::vec2(0.25f)).uniforms.material.y, 0.0f);
    d.quality.temporal = core::Temporal::Taa;
    EXPECT_EQ(render::makeFrameSetup(d, b, b, {}, 1024).uniforms.material.y, 0.0f);
    const auto joined = render::makeFrameSetup(d, b, b, {}, 1024, glm::vec2(0.25f, -0.1f));
    EXPECT_FLOAT_EQ(joined.uniforms.material.y, render::kAccumulatedTextureLodBias);
    EXPECT_FLOAT_EQ(joined.jitter.x, 0.25f);
    d.quality.renderScale = 0.5f;
    EXPECT_FLOAT_EQ(render::makeFrameSetup(d, b, b, {}, 1024, glm::vec2(0.0f)).uniforms.material.y,
                    render::kAccumulatedTextureLodBias - 1.0f);
}

TEST(FrameSetup, LightProjectionContainsTheWholeScene) {
    scene::Bounds b;
    b.add({-3, 0, -3});
    b.add({3, 1.2f, 3});
    core::FrameDesc d;
    auto fs = render::makeFrameSetup(d, b, b, {}, 4096);
    for (int i = 0; i < 8; ++i) {
        glm::vec3 p(i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y,
                    i & 4 ? b.max.z : b.min.z);
        glm::vec4 c = fs.uniforms.lightViewProj * glm::vec4(p, 1);
        EXPECT_LE(std::abs(c.x / c.w), 1.0f);
        EXPECT_LE(std::abs(c.y / c.w), 1.0f);
        float t = (-(fs.uniforms.lightView * glm::vec4(p, 1)).z - fs.uniforms.lightNear) *
                  fs.uniforms.lightInvRange;
        EXPECT_GE(t, 0.0f);
        EXPECT_LE(t, 1.0f);
    }
}

namespace {
// Scene points the camera sees: random points of the box inside the view frustum.
std::vector<glm::vec3> visiblePointsOfBox(const scene::Bounds& b, const render::FrameSetup& fs) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> U(0.0f, 1.0f);
    std::vector<glm::vec3> pts;
    for (int i = 0; i < 20000; ++i) {
        glm::vec3 p = b.min + (b.max - b.min) * glm::vec3(U(rng), U(rng), U(rng));
        glm::vec4 c = fs.uniforms.viewProj * glm::vec4(p, 1);
        if (c.w > 0 && std::abs(c.x) <= c.w && std::abs(c.y) <= c.w && std::abs(c.z) <= c.w)
            pts.push_back(p);
    }
    return pts;
}
bool inShadowMap(const render::FrameSetup& fs, glm::vec3 p) {
    glm::vec4 c = fs.uniforms.lightViewProj * glm::vec4(p, 1);
    return std::abs(c.x / c.w) <= 1.0f && std::abs(c.y / c.w) <= 1.0f;
}
core::FrameDesc viewFitDesc(glm::vec3 eye, glm::vec3 target) {
    core::FrameDesc d;
    d.quality.shadowFit = core::ShadowFit::View;
    d.camera = core::Camera{};
    d.camera->eye = {eye.x, eye.y, eye.z};
    d.camera->target = {target.x, target.y, target.z};
    return d;
}
}  // namespace

TEST(FrameSetup, AViewFittedShadowMapCoversEveryPointTheCameraSeesWithMoreTexels) {
    scene::Bounds b;
    b.add({-6, 0, -6});
    b.add({6, 1.2f, 6});
    // A close-up, a wide view from above, a view from inside the box looking along the ground.
    const std::array<std::pair<glm::vec3, glm::vec3>, 3> cams{{{{0.9f, 2.2f, 1.1f}, {0, 0.3f, 0}},
                                                               {{0, 14, 0.1f}, {0, 0, 0}},
                                                               {{-5, 0.5f, -5}, {5, 0.3f, 5}}}};
    const auto whole = render::makeFrameSetup(core::FrameDesc{}, b, b, {}, 2048);
    for (const auto& [eye, target] : cams) {
        auto fs = render::makeFrameSetup(viewFitDesc(eye, target), b, b, {}, 2048);
        auto pts = visiblePointsOfBox(b, fs);
        ASSERT_GT(pts.size(), 100u);
        for (const auto& p : pts)
            ASSERT_TRUE(inShadowMap(fs, p)) << p.x << " " << p.y << " " << p.z;
        EXPECT_LE(fs.uniforms.shadowTexel, whole.uniforms.shadowTexel);
        EXPECT_EQ(fs.uniforms.lightNear, whole.uniforms.lightNear);  // casters: the whole depth
        EXPECT_EQ(fs.uniforms.lightInvRange, whole.uniforms.lightInvRange);
    }
    // Looking down at a spot, the view sees a few units of ground: several times the density.
    auto close = render::makeFrameSetup(viewFitDesc(cams[0].first, cams[0].second), b, b, {}, 2048);
    EXPECT_LT(close.uniforms.shadowTexel * 3.0f, whole.uniforms.shadowTexel);
    EXPECT_FLOAT_EQ(close.lightLod.pixelsPerUnit * close.uniforms.shadowTexel, 1.0f);
}

TEST(FrameSetup, AViewFittedShadowMapStaysPutWhileTheCameraMovesALittle) {
    scene::Bounds b;
    b.add({-6, 0, -6});
    b.add({6, 1.2f, 6});
    glm::vec3 eye(1.5f, 0.8f, 1.8f), target(0, 0.4f, 0);
    auto a = render::makeFrameSetup(viewFitDesc(eye, target), b, b, {}, 2048);
    auto c = render::makeFrameSetup(viewFitDesc(eye + glm::vec3(1e-4f), target), b, b, {}, 2048);
    EXPECT_EQ(a.uniforms.lightViewProj, c.uniforms.lightViewProj);
    // Looking away from the scene: the whole scene's footprint, never an empty one.
    auto away = render::makeFrameSetup(viewFitDesc({0, 0.5f, 20}, {0, 0.5f, 40}), b, b, {}, 2048);
    auto whole = render::makeFrameSetup(core::FrameDesc{}, b, b, {}, 2048);
    EXPECT_EQ(away.uniforms.shadowTexel, whole.uniforms.shadowTexel);
}

TEST(FrameSetup, PointLightCountIsAParameter) {
    scene::Bounds b;
    b.add({-1, 0, -1});
    b.add({1, 1, 1});
    core::FrameDesc d;
    for (int n : {0, 12, 1000}) {
        d.pointLights.count = n;
        auto fs = render::makeFrameSetup(d, b, b, {}, 1024);
        EXPECT_EQ(int(fs.lights.size()), n);
        EXPECT_EQ(fs.uniforms.pointLightCount, n);
    }
}

TEST(SpecularEncoding, KeepsADielectricsF0ExactlyAndAMetalsColourAsF0) {
    glm::vec3 diffuse, f0;
    const glm::vec3 base(0.9f, 0.5f, 0.1f);
    // Bodhi's own materials (metallic 0) store their F0 unchanged: their G-buffer is as before.
    gpu::decodeSpecular(base, gpu::encodeSpecular(0.0f, 0.06f), diffuse, f0);
    EXPECT_EQ(diffuse, base);
    EXPECT_EQ(f0, glm::vec3(0.06f));
    gpu::decodeSpecular(base, gpu::encodeSpecular(1.0f, 0.06f), diffuse, f0);
    EXPECT_EQ(diffuse, glm::vec3(0.0f));
    EXPECT_EQ(f0, base);
    gpu::decodeSpecular(base, gpu::encodeSpecular(0.5f, 0.06f), diffuse, f0);
    EXPECT_EQ(diffuse, base * 0.5f);
    EXPECT_NEAR(f0.r, 0.5f * (gpu::kDielectricF0 + base.r), 1e-6f);
    // A tiny metallic that fp16 rounds down to exactly 1 decodes as metallic 0 with glTF's F0,
    // never as a dielectric of F0 1; a dielectric's F0 stays below 1.
    gpu::decodeSpecular(base, 1.0f, diffuse, f0);
    EXPECT_EQ(diffuse, base);
    EXPECT_EQ(f0, glm::vec3(gpu::kDielectricF0));
    EXPECT_LT(gpu::encodeSpecular(0.0f, 1.0f), 1.0f);
}

TEST(ParallaxFade, IsFullUpToATexelAPixelAndOffWhereSeveralTexelsShareAPixel) {
    EXPECT_EQ(gpu::parallaxFade(0.0f), 1.0f);
    EXPECT_EQ(gpu::parallaxFade(gpu::kParallaxFadeStart), 1.0f);
    EXPECT_EQ(gpu::parallaxFade(gpu::kParallaxFadeEnd), 0.0f);
    EXPECT_EQ(gpu::parallaxFade(100.0f), 0.0f);
    float last = 1.0f;
    for (float t = 0.0f; t < 6.0f; t += 0.25f) {
        EXPECT_LE(gpu::parallaxFade(t), last) << t;
        last = gpu::parallaxFade(t);
    }
}

TEST(SkyOcclusionSetup, EachDirectionsMapCoversTheBoundingSphereAlongAnOrthonormalBasis) {
    scene::Bounds b;
    b.add({-3, 0, -3});
    b.add({3, 1.5f, 3});
    core::Quality q;
    q.skyOcclusionDirections = 24;
    const std::vector<glm::vec3> powers(24, glm::vec3(1.0f));
    const std::vector<glm::vec3> dirs = scene::sphereDirections(24);
    const gpu::SkyOcclusionUniforms so = render::skyOcclusionUniforms(q, b, dirs, powers);
    EXPECT_EQ(so.params.x, 24.0f);
    EXPECT_EQ(so.params.w, 1.0f);
    EXPECT_NEAR(so.params.y, 1.5f * 2.0f * so.centreRadius.w / float(q.skyOcclusionSize), 1e-6f);
    const glm::vec3 c(so.centreRadius);
    for (int k = 0; k < 24; ++k) {
        const glm::vec3 w(so.dir[k]), t(so.tangent[k]), bt(so.bitangent[k]);
        EXPECT_LT(glm::length(w - dirs[std::size_t(k)]), 1e-6f);  // the directions it was given
        EXPECT_EQ(so.power[k], glm::vec4(powers[std::size_t(k)], 0.0f));
        EXPECT_NEAR(glm::dot(w, t), 0.0f, 1e-5f);
        EXPECT_NEAR(glm::dot(w, bt), 0.0f, 1e-5f);
        EXPECT_NEAR(glm::dot(t, bt), 0.0f, 1e-5f);
        EXPECT_NEAR(glm::length(t), 1.0f, 1e-5f);
        // The sphere's sky-side pole is depth 0 at the map's centre, the other pole depth 1,
        // and every corner of the box lands inside the map.
        const vec3 top = gpu::skyMapCoord(c + w * so.centreRadius.w, so.centreRadius, w, t, bt);
        const vec3 bottom = gpu::skyMapCoord(c - w * so.centreRadius.w, so.centreRadius, w, t, bt);
        EXPECT_NEAR(top.z, 0.0f, 1e-5f);
        EXPECT_NEAR(bottom.z, 1.0f, 1e-5f);
        EXPECT_NEAR(top.x, 0.5f, 1e-5f);
        EXPECT_NEAR(top.y, 0.5f, 1e-5f);
        for (int i = 0; i < 8; ++i) {
            const glm::vec3 p((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y,
                              (i & 4) ? b.max.z : b.min.z);
            const vec3 m = gpu::skyMapCoord(p, so.centreRadius, w, t, bt);
            for (int a = 0; a < 3; ++a) {
                EXPECT_GT(m[a], 0.0f);
                EXPECT_LT(m[a], 1.0f);
            }
        }
    }
    // Off, or powers that do not match the directions: the pass writes 1 (nothing occluded).
    q.skyOcclusion = false;
    EXPECT_EQ(render::skyOcclusionUniforms(q, b, dirs, powers).params.w, 0.0f);
    q.skyOcclusion = true;
    EXPECT_EQ(render::skyOcclusionUniforms(q, b, dirs, {}).params.w, 0.0f);
    EXPECT_EQ(render::skyOcclusionUniforms(q, b, scene::sphereDirections(16), powers).params.w, 0.0f);
}

TEST(SkyOcclusionSetup, TheReflectionLobeNarrowsWithRoughnessWithinItsBounds) {
    float last = 1e9f;
    for (float r : {0.0f, 0.05f, 0.1f, 0.2f, 0.4f, 0.7f, 1.0f}) {
        const float p = gpu::skyLobeExponent(r);
        EXPECT_GE(p, 1.0f);
        EXPECT_LE(p, gpu::kMaxSkyLobe);
        EXPECT_LE(p, last);
        last = p;
    }
    EXPECT_EQ(gpu::skyLobeExponent(0.0f), gpu::kMaxSkyLobe);
    EXPECT_EQ(gpu::skyLobeExponent(1.0f), 1.0f);
}

TEST(EnvBrdf, TheSplitSumIsTheLobesDirectionalAlbedoAndTheTableHoldsIt) {
    // The definition (quadrature in (cos theta, phi) of the shared cookTorrance): F0 = 1 gives
    // A + B, F0 = 0 gives B.
    auto albedo = [](float mu, float m, float f0) {
        return render::specularAlbedoByQuadrature(mu, m, f0, 1000);
    };
    for (float mu : {0.2f, 0.5f, 0.9f})
        for (float m : {0.2f, 0.4f, 0.8f}) {
            const glm::vec2 ab = render::envBrdf(mu, m, 96);
            EXPECT_NEAR(ab.x + ab.y, albedo(mu, m, 1.0f), 0.02 * albedo(mu, m, 1.0f)) << mu << " " << m;
            EXPECT_NEAR(ab.y, albedo(mu, m, 0.0f), 0.03 * albedo(mu, m, 0.0f) + 1e-3) << mu << " " << m;
        }
    const render::EnvBrdfTable t = render::envBrdfTable();
    ASSERT_EQ(t.size, gpu::kEnvBrdfSize);
    for (const glm::vec2& ab : t.texels) {
        EXPECT_GE(ab.x, 0.0f);
        EXPECT_GE(ab.y, 0.0f);
        EXPECT_LE(ab.x + ab.y, 1.02f);  // a white lobe reflects at most what arrives
    }
    // At texel centres the lookup is the entry; between them it interpolates.
    const float step = 1.0f / float(t.size - 1);
    EXPECT_EQ(t(3 * step, 7 * step), t.texels[std::size_t(7) * t.size + 3]);
    const glm::vec2 mid = t(3.5f * step, 7 * step);
    const glm::vec2 lo = t.texels[std::size_t(7) * t.size + 3], hi = t.texels[std::size_t(7) * t.size + 4];
    EXPECT_NEAR(mid.x, 0.5f * (lo.x + hi.x), 1e-5f);
}
