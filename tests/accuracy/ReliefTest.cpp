// The truth of relief mapping (accuracy/Relief.h) on generated planes whose displaced surface is
// known in closed form: a step and a cosine height field. The hit points, the normals and the
// shadows the relief casts on itself are checked against the analytic surface; the micro-mesh's
// size against its budget. The renderer's error against this truth is in RegressionTest.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "accuracy/PathTracer.h"
#include "accuracy/Relief.h"
#include "tests/accuracy/HeightPlane.h"

namespace bodhi::accuracy {
namespace {

constexpr float kPi = 3.14159265358979f;

// The plane y = 0 over x, z in [-1, 1], uv = (x + 1) / 2, (z + 1) / 2 (so L = 2 world units a
// uv unit), white, with a height map of `size` texels a side whose texel (i, j) is h(u at its
// centre).
template <class H>
scene::Scene heightPlane(int size, H h, float uvScale = 1.0f) {
    scene::Scene s = test::uvPlane(1.0f);
    scene::Image img;
    img.width = img.height = size;
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            const auto v = std::uint8_t(std::lround(255.0f * h((i + 0.5f) / size)));
            img.rgba8.insert(img.rgba8.end(), {v, v, v, 255});
        }
    s.images.push_back(img);
    scene::Material m;
    m.name = "relief";
    m.baseColor = {1, 1, 1, 1};
    m.roughness = 0.5f;
    m.heightImage = 0;
    m.uvScale = uvScale;
    s.materials.push_back(m);
    s.meshes.push_back({0, 6, 0, {}});
    return s;
}

// The step: high (h = 1) where u < 1/2 (x < 0), low (h = 0) beyond, 64 texels a side.
scene::Scene stepPlane() {
    return heightPlane(64, [](float u) { return u < 0.5f ? 1.0f : 0.0f; });
}

constexpr float kDepthUv = 0.1f;           // quality.parallax_scale
constexpr float kDepth = kDepthUv * 2.0f;  // world units: L = 2
// Between texel centres the step's bilinear height ramps over one texel: x within this of 0.
constexpr float kRamp = 2.0f / 64.0f * 0.5f + 1e-3f;

TEST(ReliefTruth, AStepIsTracedAtItsTwoLevelsAndItsWallStopsARay) {
    const ReliefScene relief = displaceHeightFields(stepPlane(), kDepthUv);
    EXPECT_EQ(relief.stats.meshes, 1u);
    EXPECT_EQ(relief.stats.triangles, 2u * 128 * 128);  // two micro-edges a texel
    EXPECT_FALSE(relief.stats.clamped);
    RayScene rays(relief.scene);
    const glm::vec3 down(0, -1, 0);
    // Straight down: the top at y = 0, the floor `kDepth` below.
    EXPECT_NEAR(1.0f - rays.hitDistance({-0.5f, 1, 0.3f}, down, 10), 0.0f, 1e-5f);
    EXPECT_NEAR(1.0f - rays.hitDistance({0.5f, 1, -0.3f}, down, 10), -kDepth, 1e-5f);
    // Down at 45 degrees towards the high side, over the floor: a flat surface (or a UV shift)
    // would be met at y = 0, x = 0.15; the step's wall stops it at x = 0, y = -0.15.
    const glm::vec3 o(0.25f, 0.1f, 0.2f), d = glm::normalize(glm::vec3(-1, -1, 0));
    const glm::vec3 p = o + d * rays.hitDistance(o, d, 10);
    EXPECT_NEAR(p.x, 0.0f, kRamp);
    EXPECT_NEAR(p.y, -0.15f, kRamp);
    // The wall shadows the floor within kDepth of it from a sun at 45 degrees over the top.
    const glm::vec3 sun = glm::normalize(glm::vec3(-1, 1, 0));
    EXPECT_TRUE(rays.occluded({0.1f, -kDepth + 1e-4f, 0}, sun, 10));
    EXPECT_TRUE(rays.occluded({0.18f, -kDepth + 1e-4f, 0.5f}, sun, 10));
    EXPECT_FALSE(rays.occluded({0.25f, -kDepth + 1e-4f, 0}, sun, 10));
    EXPECT_FALSE(rays.occluded({-0.5f, 1e-4f, 0}, sun, 10));
}

// h(u) = 0.5 + 0.5 cos(8 pi u): four waves across, 256 texels a side.
float wave(float u) {
    return 0.5f + 0.5f * std::cos(8.0f * kPi * u);
}
float waveY(float x) {  // the analytic displaced surface
    return -(1.0f - wave((x + 1.0f) * 0.5f)) * kDepth;
}
float waveSlope(float x) {  // dy/dx
    return -4.0f * kPi * std::sin(8.0f * kPi * (x + 1.0f) * 0.5f) * 0.5f * kDepth;
}

TEST(ReliefTruth, ACosineHeightFieldIsHitOnItsAnalyticSurfaceWithItsNormal) {
    const ReliefScene relief = displaceHeightFields(heightPlane(256, wave), kDepthUv);
    RayScene rays(relief.scene);
    // 8-bit heights (half a step: 0.002 of the depth) and the piecewise-linear interpolant
    // between texel centres (h'' / 8 a texel squared: 0.0006) bound the surface's error.
    const float tolY = 0.003f * kDepth + 1e-5f;
    Rng rng(5);
    int n = 0;
    double worstY = 0.0, worstT = 0.0, worstN = 0.0;
    for (int k = 0; k < 400; ++k) {
        // Origins above the field, directions 20-80 degrees below the horizon, any azimuth.
        const glm::vec3 o(rng.uniform() * 1.2f - 0.6f, 0.05f, rng.uniform() * 1.2f - 0.6f);
        const float elev = glm::radians(20.0f + 60.0f * rng.uniform());
        const float az = 2.0f * kPi * rng.uniform();
        const glm::vec3 d(std::cos(elev) * std::cos(az), -std::sin(elev),
                          std::cos(elev) * std::sin(az));
        RayScene::Hit hit;
        ASSERT_TRUE(rays.intersect(o, d, 10, hit));
        const glm::vec3 p = o + d * hit.t;
        worstY = std::max(worstY, double(std::abs(p.y - waveY(p.x))));
        // The analytic first crossing: a fine march of the closed form, then bisection.
        float lo = 0.0f, hi = 0.0f;
        for (float t = 0.0f; t < 2.0f; t += 1e-4f) {
            const glm::vec3 q = o + d * t;
            if (q.y <= waveY(q.x)) {
                hi = t;
                break;
            }
            lo = t;
        }
        ASSERT_GT(hi, 0.0f);
        for (int i = 0; i < 30; ++i) {
            const float mid = 0.5f * (lo + hi);
            const glm::vec3 q = o + d * mid;
            (q.y <= waveY(q.x) ? hi : lo) = mid;
        }
        // A vertical error e moves the hit along the ray by at most e over the ray's angle to
        // the surface; rays nearly tangent to a crest are left out of this bound.
        const float sinTo = std::abs(glm::dot(d, glm::normalize(glm::vec3(-waveSlope(p.x), 1, 0))));
        if (sinTo > 0.2f) {
            worstT = std::max(worstT, double(std::abs(hit.t - hi)) * sinTo);
            ++n;
        }
        // The displaced surface's normal, interpolated as the tracer shades it.
        const std::uint32_t* idx = &relief.scene.indices[std::size_t(hit.triangle) * 3];
        const glm::vec3 nrm =
            glm::normalize(relief.scene.vertices[idx[0]].normal * (1.0f - hit.u - hit.v) +
                           relief.scene.vertices[idx[1]].normal * hit.u +
                           relief.scene.vertices[idx[2]].normal * hit.v);
        const glm::vec3 want = glm::normalize(glm::vec3(-waveSlope(p.x), 1.0f, 0.0f));
        worstN = std::max(worstN, double(glm::length(nrm - want)));
    }
    RecordProperty("worst_height_error", std::to_string(worstY));
    RecordProperty("worst_distance_error", std::to_string(worstT));
    RecordProperty("worst_normal_error", std::to_string(worstN));
    EXPECT_GT(n, 300);
    EXPECT_LT(worstY, tolY);
    EXPECT_LT(worstT, 2.0f * tolY);
    // The normal from the height map's 8-bit differences a texel apart: within ~3 degrees.
    EXPECT_LT(worstN, 0.06);
}

// The path-traced truth of the step under a sun at 45 degrees over the top and a black sky,
// looked at from straight above the floor: dark within kDepth of the wall, lit beyond, as the
// analytic shadow says; with relief mapping off the truth is the flat plane, lit everywhere.
TEST(ReliefTruth, ThePathTracedStepShadowsItsFloorWhereTheAnalyticShadowFalls) {
    const scene::Scene s = stepPlane();
    RayScene flatRays(s);
    const scene::LatLong sky = scene::constantLatLong(glm::vec3(0.0f));
    PathTracer tracer(s, flatRays, sky);
    render::FrameSetup fs;
    auto& u = fs.uniforms;
    const int w = 40, h = 8;
    const glm::vec3 eye(0.2f, 2.0f, 0.0f);
    u.view = glm::lookAt(eye, {0.2f, 0.0f, 0.0f}, {0, 0, -1});
    // 0.4 world units across the floor (x in [0, 0.4]).
    const float fovY = 2.0f * std::atan(0.2f * h / w / (2.0f + kDepth));
    u.proj = glm::perspective(fovY, float(w) / h, 0.1f, 10.0f);
    u.viewProj = u.proj * u.view;
    u.invViewProj = glm::inverse(u.viewProj);
    u.eyePos = glm::vec4(eye, 1);
    u.sunDir = glm::vec4(glm::normalize(glm::vec3(-1, 1, 0)), 0);
    u.sunRadiance = {1, 1, 1, 0};
    u.viewport = {float(w), float(h), 1.0f / w, 1.0f / h};
    u.exposure = 1.0f;
    u.skyIntensity = 1.0f;
    u.parallaxOn = 1.0f;
    u.parallaxScale = kDepthUv;
    const PathOptions o{.samplesPerPixel = 4, .bounces = 1, .progress = false};
    const PathImage img = tracer.render(fs, o);
    EXPECT_EQ(img.relief.meshes, 1u);
    u.parallaxOn = 0.0f;
    const PathImage flat = tracer.render(fs, o);
    EXPECT_EQ(flat.relief.meshes, 0u);
    int checked = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // The floor point at the pixel's centre (x across the image, +x to the right).
            const float wx = (x + 0.5f) / w * 0.4f;
            const std::size_t i = std::size_t(y) * w + x;
            const float lum = img.radiance.data[i * 3 + 1];
            EXPECT_GT(flat.radiance.data[i * 3 + 1], 0.05f) << x;
            const float pixel = 0.4f / w;
            // Left out: the wall's ramp, and the shadow's edge, which the ramp moves by up to
            // half its width.
            if ((wx > kDepth - kRamp - pixel && wx < kDepth + pixel) || wx < kRamp + pixel)
                continue;
            ++checked;
            if (wx < kDepth)
                EXPECT_EQ(lum, 0.0f) << "pixel " << x << " at x = " << wx << " is in the shadow";
            else
                EXPECT_GT(lum, 0.05f) << "pixel " << x << " at x = " << wx << " is lit";
        }
    EXPECT_GT(checked, 160);
}

TEST(ReliefTruth, AMicroMeshPastItsBudgetIsCoarsenedNotRefused) {
    // A uv scale of a million would ask for 2 x (4096 segments)^2 triangles and more.
    const scene::Scene huge = heightPlane(256, wave, 1e6f);
    const ReliefScene r = displaceHeightFields(huge, kDepthUv, 5000);
    EXPECT_LE(r.stats.triangles, 5000u);
    EXPECT_GE(r.stats.triangles, 2u);
    EXPECT_TRUE(r.stats.clamped);
    EXPECT_GT(r.stats.texelsPerSegment, 1000.0);
    // A budget smaller than the mesh keeps one micro-triangle a triangle.
    EXPECT_EQ(displaceHeightFields(huge, kDepthUv, 1).stats.triangles, 2u);
    // No depth, no displacement: the plane as it is.
    const ReliefScene none = displaceHeightFields(stepPlane(), 0.0f);
    EXPECT_EQ(none.stats.meshes, 0u);
    EXPECT_EQ(none.scene.indices.size(), 6u);
    // A mesh with no uv area cannot be displaced: kept flat.
    scene::Scene degenerate = stepPlane();
    for (auto& v : degenerate.vertices) v.uv = {0.5f, 0.5f};
    const ReliefScene flat = displaceHeightFields(degenerate, kDepthUv);
    EXPECT_EQ(flat.stats.meshes, 0u);
    EXPECT_EQ(flat.scene.indices.size(), 6u);
}

}  // namespace
}  // namespace bodhi::accuracy
