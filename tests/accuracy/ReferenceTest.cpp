// The Embree reference on scenes whose answer is known in closed form (no GPU involved).
#include <gtest/gtest.h>

#include <cmath>

#include "accuracy/PathTracer.h"
#include "accuracy/Reference.h"
#include "renderer/FrameSetup.h"
#include "renderer/gpu/ShadingMath.h"

namespace bodhi::accuracy {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A horizontal square of half-size h at height y, facing +Y.
void addSquare(scene::Scene& s, float y, float h) {
    auto base = std::uint32_t(s.vertices.size());
    for (auto [x, z] : {std::pair{-h, -h}, {h, -h}, {h, h}, {-h, h}}) {
        scene::Vertex v{};
        v.position = {x, y, z};
        v.normal = {0, 1, 0};
        s.vertices.push_back(v);
        s.bounds.add(v.position);
    }
    s.indices.insert(s.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
}

GBuffer pointsOnGround(const std::vector<glm::vec3>& points) {
    GBuffer g;
    g.width = int(points.size());
    g.height = 1;
    for (auto p : points) {
        g.position.push_back(p);
        g.normal.push_back({0, 1, 0});
        g.viewDepth.push_back(3.0f);
        g.geometry.push_back(1);
    }
    return g;
}

ReferenceOptions quiet(int rays = 64) {
    ReferenceOptions o;
    o.aoRays = rays;
    o.aoRadius = 0.35f;
    o.progress = false;
    return o;
}

TEST(Reference, AmbientOcclusionOfAnOpenPlaneIsZero) {
    scene::Scene s;
    addSquare(s, 0.0f, 50.0f);
    RayScene rays(s);
    Image ao = traceAo(rays, pointsOnGround({{0, 0, 0}, {3, 0, -2}, {-10, 0, 7}}), quiet());
    for (float v : ao.data) EXPECT_EQ(v, 1.0f);  // visibility 1 = no occlusion at all
}

TEST(Reference, PointUnderALargeOccluderIsFullyShadowed) {
    scene::Scene s;
    addSquare(s, 0.0f, 50.0f);
    addSquare(s, 1.0f, 5.0f);  // the occluder, 1 unit above the ground
    RayScene rays(s);
    GBuffer g = pointsOnGround({{0, 0, 0}, {4, 0, 4}, {20, 0, 0}});
    Reference ref = traceReference(rays, g, glm::normalize(glm::vec3(0.2f, 1.0f, 0.1f)), quiet());
    EXPECT_EQ(ref.shadow.data[0], 0.0f);
    EXPECT_EQ(ref.shadow.data[1], 0.0f);
    EXPECT_EQ(ref.shadow.data[2], 1.0f);  // out in the open
}

TEST(Reference, CeilingOcclusionIsTheCosineWeightedShareOfRaysThatReachIt) {
    // Under an infinite ceiling at height h a direction at angle theta meets it at h / cos theta,
    // within R when cos theta > h / R; cos^2 theta is uniform for cosine-weighted rays, so the
    // visibility within R is (h / R)^2 exactly, and 1 for a ceiling beyond R.
    const float radius = 0.35f;
    for (float height : {0.035f, 0.15f, 0.3f, 0.5f}) {
        scene::Scene s;
        addSquare(s, 0.0f, 50.0f);
        addSquare(s, height, 50.0f);
        RayScene rays(s);
        Image ao = traceAo(rays, pointsOnGround({{0, 0, 0}}), quiet(1024));
        const double q = std::min(1.0, double(height) / radius);
        // 1024 stratified rays: the estimate's standard error is below 0.5 / 32.
        EXPECT_NEAR(ao.data[0], q * q, 0.01) << "ceiling at " << height;
        if (height > radius) {
            EXPECT_EQ(ao.data[0], 1.0f);
        }
    }
}

// A vertical wall at distance d along `axis`, facing back to the origin, h tall, 400 long.
void addWall(scene::Scene& s, float d, float h, glm::vec3 axis = {1, 0, 0}) {
    auto base = std::uint32_t(s.vertices.size());
    const glm::vec3 along = glm::cross(axis, glm::vec3(0, 1, 0));
    for (auto [a, y] : {std::pair{-200.0f, 0.0f}, {200.0f, 0.0f}, {200.0f, h}, {-200.0f, h}}) {
        scene::Vertex v{};
        v.position = axis * d + along * a + glm::vec3(0, y, 0);
        v.normal = -axis;
        s.vertices.push_back(v);
        s.bounds.add(v.position);
    }
    s.indices.insert(s.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

Reference skyLightOf(const scene::Scene& s, const GBuffer& g, const scene::LatLong& sky,
                     int raysPerPixel) {
    RayScene rays(s);
    SkySampler sampler(sky);
    ReferenceOptions o = quiet();
    o.skyRays = raysPerPixel;
    Reference ref;
    traceSkyLight(rays, g, sampler, o, ref);
    return ref;
}

TEST(Reference, SkyVisibilityBesideAWallIsItsFormFactorsComplement) {
    // A point on the ground at distance d from an infinitely long wall of height H: the wall's
    // form factor from the point is (1 - d / sqrt(d^2 + H^2)) / 2, so a uniform sky is seen by
    // the rest. (H -> infinity: half the sky.)
    const scene::LatLong sky = scene::constantLatLong(glm::vec3(1.0f, 0.5f, 0.25f));
    for (auto [d, h] : {std::pair{0.5f, 1.0f}, {1.0f, 0.5f}, {0.2f, 50.0f}}) {
        scene::Scene s;
        addSquare(s, 0.0f, 100.0f);
        addWall(s, d, h);
        const Reference ref = skyLightOf(s, pointsOnGround({{0, 0, 0}}), sky, 4096);
        const double want = 1.0 - 0.5 * (1.0 - d / std::sqrt(double(d) * d + double(h) * h));
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(ref.skyVisibility.data[c], want, 0.02) << "d " << d << " H " << h;
        // The open estimate of a uniform sky is pi L exactly in expectation.
        EXPECT_NEAR(ref.skyOpen.data[0], kPi, 0.03 * kPi);
    }
}

TEST(Reference, SkyVisibilityInACornerOfTwoTallWallsIsAQuarter) {
    const scene::LatLong sky = scene::constantLatLong(glm::vec3(1.0f));
    scene::Scene s;
    addSquare(s, 0.0f, 100.0f);
    addWall(s, 0.3f, 100.0f, {1, 0, 0});
    addWall(s, 0.3f, 100.0f, {0, 0, 1});
    const Reference ref = skyLightOf(s, pointsOnGround({{0, 0, 0}}), sky, 4096);
    EXPECT_NEAR(ref.skyVisibility.data[0], 0.25, 0.02);
    EXPECT_NEAR(ref.skyLight.data[0], 0.25 * kPi, 0.03 * kPi);
}

TEST(Reference, SkyLightUnderAPeakedSkySeesTheSourceOnlyWhereTheWallDoesNotHideIt) {
    // A small bright source low in +X: a point whose wall (x = 0.5, tall) hides it gets almost
    // none of it, a point beyond the wall's end gets all of it.
    scene::LatLong sky = scene::constantLatLong(glm::vec3(0.01f), 128, 64);
    const glm::vec3 src = glm::normalize(glm::vec3(1.0f, 0.3f, 0.0f));
    for (int y = 0; y < sky.height; ++y)
        for (int x = 0; x < sky.width; ++x) {
            const glm::vec3 d =
                scene::latLongUvToDir({(x + 0.5f) / sky.width, (y + 0.5f) / sky.height});
            if (glm::dot(d, src) > 0.995f)
                sky.texels[std::size_t(y) * sky.width + x] = glm::vec3(500.0f);
        }
    scene::Scene s;
    addSquare(s, 0.0f, 100.0f);
    addWall(s, 0.5f, 10.0f);
    const Reference ref = skyLightOf(s, pointsOnGround({{0, 0, 0}, {2, 0, 0}}), sky, 1024);
    EXPECT_LT(ref.skyVisibility.data[0], 0.5);
    EXPECT_GT(ref.skyVisibility.data[3], 0.98);
}

TEST(Reference, IrradianceTableIsExactAtTheZenithUnderALowSun) {
    // Flat floors face the zenith exactly. Under a sun 5 degrees up, E changes fast with the
    // normal there, so a table that clamps the pole to a row beside it is off by percents.
    scene::LatLong sky = scene::constantLatLong(glm::vec3(0.2f), 128, 64);
    const glm::vec3 sun = glm::normalize(glm::vec3(0.0f, 0.09f, -1.0f));
    for (int y = 0; y < sky.height; ++y)
        for (int x = 0; x < sky.width; ++x) {
            glm::vec3 d = scene::latLongUvToDir({(x + 0.5f) / sky.width, (y + 0.5f) / sky.height});
            if (glm::dot(d, sun) > 0.995f)
                sky.texels[std::size_t(y) * sky.width + x] = glm::vec3(500.0f);
        }
    IrradianceTable table(sky, 64, 33);
    for (glm::vec3 n : {glm::vec3(0, 1, 0), glm::vec3(0, -1, 0)}) {
        glm::vec3 brute = scene::bruteForceIrradiance(sky, n);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(table(n)[c], brute[c], 1e-3f * brute[c]) << n.y;
    }
    EXPECT_LT(table.maxRelativeError(), 0.2);  // it checks itself at the axes too
}

TEST(Reference, ShIrradianceOfAConstantSkyMatchesBruteForce) {
    const glm::vec3 radiance(0.7f, 0.5f, 0.25f);
    scene::LatLong sky = scene::constantLatLong(radiance, 128, 64);
    auto sh = scene::projectIrradianceSH(sky);
    gpu::vec4 shArr[9];
    for (int i = 0; i < 9; ++i) shArr[i] = gpu::vec4(sh[i], 0.0f);
    IrradianceTable table(sky, 32, 16);
    for (glm::vec3 n : {glm::vec3(0, 1, 0), glm::vec3(0, -1, 0), glm::vec3(1, 0, 0),
                        glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f))}) {
        glm::vec3 brute = scene::bruteForceIrradiance(sky, n);
        glm::vec3 fromSh = gpu::shIrradiance(shArr, n);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(brute[c], 3.14159265f * radiance[c], 1e-3f * radiance[c]);
            EXPECT_NEAR(fromSh[c], brute[c], 1e-3f * brute[c]);
            EXPECT_NEAR(table(n)[c], brute[c], 1e-3f * brute[c]);
        }
    }
}

TEST(Reference, GBufferReconstructionRecoversWorldPositions) {
    // Project known points with the renderer's own matrices, write them as a depth stage, and
    // check gbufferFromFrame inverts it (including the top-down row flip).
    core::FrameDesc d;
    d.width = 16;
    d.height = 16;
    scene::Bounds b;
    b.add({-1, 0, -1});
    b.add({1, 1, 1});
    std::array<glm::vec3, 9> sh{};
    auto setup = render::makeFrameSetup(d, b, b, sh, 1024.0f);
    const auto& u = setup.uniforms;
    core::FrameImage frame;
    core::StageImage depth, normals;
    depth.stage = core::Stage::Depth;
    normals.stage = core::Stage::Normals;
    for (auto* s : {&depth, &normals}) {
        s->rawWidth = s->width = 16;
        s->rawHeight = s->height = 16;
        s->rgba32f.assign(16 * 16 * 4, 0.0f);
    }
    for (std::size_t i = 0; i < 256; ++i) depth.rgba32f[i * 4] = 1.0f;  // sky
    glm::vec3 p(0.3f, 0.4f, -0.2f);
    glm::vec4 clip = u.viewProj * glm::vec4(p, 1.0f);
    glm::vec3 ndc = glm::vec3(clip) / clip.w;
    // Pick the pixel containing p, then the exact point on its centre ray at p's depth.
    int px = int((ndc.x * 0.5f + 0.5f) * 16), glRow = int((ndc.y * 0.5f + 0.5f) * 16);
    int row = 15 - glRow;
    glm::vec4 centre((px + 0.5f) / 16 * 2 - 1, (glRow + 0.5f) / 16 * 2 - 1, ndc.z, 1.0f);
    glm::vec4 w = u.invViewProj * centre;
    glm::vec3 expected = glm::vec3(w) / w.w;
    std::size_t i = std::size_t(row) * 16 + px;
    depth.rgba32f[i * 4] = ndc.z * 0.5f + 0.5f;
    normals.rgba32f[i * 4 + 1] = 1.0f;
    frame.stages = {depth, normals};
    GBuffer g = gbufferFromFrame(frame, u.invViewProj);
    ASSERT_TRUE(g.geometry[i]);
    EXPECT_NEAR(glm::length(g.position[i] - expected), 0.0f, 1e-4f);
    EXPECT_NEAR(glm::length(g.position[i] - p), 0.0f, 0.2f);  // same pixel: close to p
    int skyCount = 0;
    for (auto m : g.geometry) skyCount += m == 0;
    EXPECT_EQ(skyCount, 255);
}

}  // namespace
}  // namespace bodhi::accuracy
