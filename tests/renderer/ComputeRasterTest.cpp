// The compute rasteriser (quality.raster = compute) against the GPU's raster units on the same
// frames: coverage, depth, normals and the shadow, on scenes built for its known failure modes
// (triangles across the near plane, screen-filling triangles, sub-pixel triangles, back faces),
// glTF materials the rasteriser itself must know (alpha MASK/BLEND cut-outs, single-sided
// culling; metallic for the composite) and the final image of the default scene. On llvmpipe
// this runs the portable two-pass path.
//
// Tolerances, and why:
//  - coverage: the paths sample pixel centres of the same snapped (1/256 px) vertices with a
//    top-left tie rule, but large triangles' edge functions are evaluated in float where the
//    hardware uses exact integers, so pixels exactly on a shared edge may go to the neighbour:
//    at most 0.5 % of pixels may differ in coverage (edges, not areas);
//  - depth: the compute path stores the ray-plane depth in float, the hardware D24: 1e-5;
//  - normals where both paths see the same surface: 0.02 (fp16 targets, normalisation order);
//  - final image of the default scene: mean under 0.5 levels, under 0.5 % of pixels off by > 24
//    levels (silhouette pixels whose triangle differs between the paths change colour outright).
#include <gtest/gtest.h>

#include <cmath>

#include "renderer/Renderer.h"
#include "renderer/scene/Scene.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using core::Raster;
using core::Stage;

namespace {

struct Pair {
    core::FrameImage compute, hardware;
};

Pair renderBoth(render::Renderer& r, core::FrameDesc d) {
    Pair p;
    d.quality.raster = Raster::Compute;
    p.compute = r.render(d);
    d.quality.raster = Raster::Hardware;
    p.hardware = r.render(d);
    EXPECT_TRUE(p.compute.ok()) << p.compute.error;
    EXPECT_TRUE(p.hardware.ok()) << p.hardware.error;
    return p;
}

struct GBufferDiff {
    std::size_t pixels = 0, coverageDiff = 0, covered = 0, depthBad = 0, normalBad = 0;
    double maxDepth = 0, maxNormal = 0;
};

GBufferDiff compareGBuffer(const Pair& p) {
    GBufferDiff g;
    const auto& dc = test::stageOf(p.compute, Stage::Depth);
    const auto& dh = test::stageOf(p.hardware, Stage::Depth);
    const auto& nc = test::stageOf(p.compute, Stage::Normals);
    const auto& nh = test::stageOf(p.hardware, Stage::Normals);
    g.pixels = std::size_t(dc.rawWidth) * dc.rawHeight;
    for (int y = 0; y < dc.rawHeight; ++y)
        for (int x = 0; x < dc.rawWidth; ++x) {
            float zc = test::rawAt(dc, x, y, 0), zh = test::rawAt(dh, x, y, 0);
            bool cc = zc < 1.0f, ch = zh < 1.0f;
            if (cc != ch) {
                ++g.coverageDiff;
                continue;
            }
            if (!cc) continue;
            ++g.covered;
            double dz = std::abs(double(zc) - zh);
            g.maxDepth = std::max(g.maxDepth, dz);
            if (dz > 1e-5) {
                ++g.depthBad;  // a different surface won the pixel (a tie along an edge)
                continue;
            }
            double dn = 0;
            for (int c = 0; c < 4; ++c)
                dn = std::max(
                    dn, double(std::abs(test::rawAt(nc, x, y, c) - test::rawAt(nh, x, y, c))));
            g.maxNormal = std::max(g.maxNormal, dn);
            g.normalBad += dn > 0.02;
        }
    return g;
}

void expectSameGBuffer(const Pair& p, const char* what) {
    auto g = compareGBuffer(p);
    ASSERT_GT(g.covered, g.pixels / 10) << what << ": the scene should cover the view";
    EXPECT_LE(double(g.coverageDiff), 0.005 * g.pixels) << what;
    EXPECT_LE(double(g.depthBad), 0.005 * g.pixels) << what;
    EXPECT_LE(double(g.normalBad), 0.005 * g.pixels)
        << what << " (max normal diff " << g.maxNormal << ")";
}

core::FrameDesc gbufferDesc(glm::vec3 eye, glm::vec3 target, int w, int h) {
    auto d = test::cameraDesc(eye, target, w, h);
    d.stages = {Stage::Depth, Stage::Normals, Stage::Shadow};
    return d;
}

}  // namespace

TEST(ComputeRaster, MatchesTheHardwareOnLargeSmallAndSubPixelTriangles) {
    auto dir = test::tempDir("craster_sizes");
    // A floor of two screen-filling triangles, a dense sphere (thousands of few-pixel triangles)
    // and a far small sphere whose triangles are much smaller than a pixel.
    auto r = test::makeRenderer(
        dir, {test::quad(1, 0.0f, {-20, -20}, {20, 20}), test::uvSphere({0, 1, 0}, 1.0f, 96, 48),
              test::uvSphere({3, 0.6f, -12}, 0.6f, 128, 64)});
    auto p = renderBoth(r, gbufferDesc({0, 2.0f, 5.0f}, {0, 0.8f, 0}, 128, 96));
    expectSameGBuffer(p, "sizes");
}

TEST(ComputeRaster, ClipsTrianglesThatCrossTheNearPlane) {
    auto dir = test::tempDir("craster_near");
    // The camera stands on a floor and inside a wall's plane span: both cross the near plane,
    // with vertices behind the eye (w < 0) that a naive projection would fold onto the screen.
    auto r = test::makeRenderer(
        dir, {test::quad(1, 0.0f, {-50, -50}, {50, 50}), test::quad(0, 0.3f, {-1, -50}, {5, 50})});
    auto p = renderBoth(r, gbufferDesc({0, 0.5f, 0}, {0, 0.4f, -3}, 96, 64));
    expectSameGBuffer(p, "near plane");
}

TEST(ComputeRaster, FlipsTheNormalOfBackFacesAsTheHardwareDoes) {
    auto dir = test::tempDir("craster_back");
    // A quad facing +z seen from behind: both paths keep it (no culling) and flip its normal.
    auto r = test::makeRenderer(dir, {test::quad(2, 0.0f, {-3, -3}, {3, 3})});
    auto d = gbufferDesc({0.3f, 0.2f, -4.0f}, {0, 0, 0}, 64, 48);
    auto p = renderBoth(r, d);
    expectSameGBuffer(p, "back face");
    const auto& n = test::stageOf(p.compute, Stage::Normals);
    EXPECT_LT(test::rawAt(n, 32, 24, 2), -0.9f) << "the normal should face the viewer (-z)";
}

TEST(ComputeRaster, ShadowMatchesTheHardwareShadowMap) {
    auto dir = test::tempDir("craster_shadow");
    auto r = test::makeRenderer(
        dir, {test::quad(1, 0.0f, {-6, -6}, {6, 6}), test::uvSphere({0, 1.2f, 0}, 0.8f, 64, 32)});
    auto d = gbufferDesc({0, 4.0f, 6.0f}, {0, 0.5f, 0}, 96, 64);
    // Both filters: VSM's RG32F moments and EVSM's RGBA32F ones (the resolve's other build).
    for (auto filter : {core::ShadowFilter::Vsm, core::ShadowFilter::Evsm}) {
        SCOPED_TRACE(filter == core::ShadowFilter::Vsm ? "vsm" : "evsm");
        d.quality.shadowFilter = filter;
        auto p = renderBoth(r, d);
        const auto& sc = test::stageOf(p.compute, Stage::Shadow);
        const auto& sh = test::stageOf(p.hardware, Stage::Shadow);
        std::size_t lit = 0, shadowed = 0, differ = 0;
        const std::size_t n = std::size_t(sc.rawWidth) * sc.rawHeight;
        for (int y = 0; y < sc.rawHeight; ++y)
            for (int x = 0; x < sc.rawWidth; ++x) {
                bool a = test::rawAt(sc, x, y, 0) > 0.5f, b = test::rawAt(sh, x, y, 0) > 0.5f;
                lit += a;
                shadowed += !a;
                differ += a != b;
            }
        EXPECT_GT(shadowed, n / 50) << "the sphere should cast a shadow on the floor";
        EXPECT_GT(lit, n / 4);
        EXPECT_LE(double(differ), 0.01 * n) << "lit/shadowed disagree on " << differ << " of " << n;
    }
}

TEST(ComputeRaster, MatchesTheHardwareOnMaskedBlendedSingleSidedAndMetallicMaterials) {
    auto dir = test::tempDir("craster_materials");
    scene::Scene s;
    // A floor; above it a MASK quad cut by a checker of 4x4 texels (its own alpha test in the
    // compute rasteriser, in the G-buffer and the shadow map), a BLEND quad at alpha 0.5 (the
    // dither), and a metallic single-sided wall with a back-facing twin just behind it.
    test::addQuad(s, {-4, 0, 4}, {8, 0, 0}, {0, 0, -8},
                  test::gltfMaterial({0.8f, 0.8f, 0.8f, 1}, 0, 1));
    auto mask = test::gltfMaterial({0.3f, 0.7f, 0.3f, 1}, 0, 0.6f);
    mask.alphaMode = scene::AlphaMode::Mask;
    mask.albedoImage = test::addImage(
        s, 4, 4, [](int x, int y) { return glm::u8vec4(255, 255, 255, (x + y) % 2 ? 255 : 0); });
    test::addQuad(s, {-2.5f, 0.8f, 1}, {2, 0, 0}, {0, 0, -2}, mask);
    auto blend = test::gltfMaterial({0.7f, 0.3f, 0.3f, 0.5f}, 0, 0.6f);
    blend.alphaMode = scene::AlphaMode::Blend;
    test::addQuad(s, {0.5f, 0.8f, 1}, {2, 0, 0}, {0, 0, -2}, blend);
    // Rough enough that the point lights' highlights do not turn the paths' fp16 normal and
    // depth differences into large relative ones.
    auto metal = test::gltfMaterial({0.9f, 0.6f, 0.2f, 1}, 1, 0.7f);
    metal.doubleSided = false;
    test::addQuad(s, {-1, 0.1f, -1.5f}, {2, 0, 0}, {0, 1.5f, 0}, metal);
    test::addQuad(s, {1, 0.1f, -1.6f}, {-2, 0, 0}, {0, 1.5f, 0}, metal);
    auto r = test::rendererFor(dir, s);
    auto d = gbufferDesc({0.4f, 3.5f, 4.0f}, {0, 0.3f, -0.3f}, 96, 64);
    d.stages = {Stage::Depth, Stage::Normals, Stage::Shadow, Stage::Composite};
    auto p = renderBoth(r, d);
    expectSameGBuffer(p, "materials");
    const auto& sc = test::stageOf(p.compute, Stage::Shadow);
    const auto& sh = test::stageOf(p.hardware, Stage::Shadow);
    const auto& cc = test::stageOf(p.compute, Stage::Composite);
    const auto& ch = test::stageOf(p.hardware, Stage::Composite);
    const auto& depth = test::stageOf(p.hardware, Stage::Depth);
    const glm::vec3 sun =
        glm::normalize(glm::vec3(d.light.direction[0], d.light.direction[1], d.light.direction[2]));
    std::size_t n = std::size_t(sc.rawWidth) * sc.rawHeight, shadowDiffer = 0, colourDiffer = 0;
    for (int y = 0; y < sc.rawHeight; ++y)
        for (int x = 0; x < sc.rawWidth; ++x) {
            // The BLEND quad's dithered shadow is all edges, and each path's VSM derivative rule
            // (2x2 quads with discarded lanes, or the nearer neighbour texel) gives it another
            // variance: the compute path lets about twice the light through (README). Points
            // whose way to the sun crosses that quad are left out.
            const glm::vec3 w = test::worldAt(d, depth, x, y);
            const glm::vec3 q = w - sun * ((0.8f - w.y) / -sun.y);
            if (w.y < 0.8f && q.x > 0.4f && q.x < 2.6f && q.z > -1.1f && q.z < 1.1f) continue;
            shadowDiffer += (test::rawAt(sc, x, y, 0) > 0.5f) != (test::rawAt(sh, x, y, 0) > 0.5f);
            float m = 0;
            for (int c = 0; c < 3; ++c)
                m = std::max(m, std::abs(test::rawAt(cc, x, y, c) - test::rawAt(ch, x, y, c)) /
                                    (0.05f + std::abs(test::rawAt(ch, x, y, c))));
            colourDiffer += m > 0.1f;  // a metal's tinted specular or the wrong albedo show here
        }
    EXPECT_LE(double(shadowDiffer), 0.01 * n) << "lit/shadowed disagree on " << shadowDiffer;
    EXPECT_LE(double(colourDiffer), 0.01 * n) << "composite differs by > 10 % on " << colourDiffer;
}

namespace {
struct ImageDiff {
    double mean = 0;
    double bigFraction = 0;  // pixels off by more than 24 levels in a channel
};

ImageDiff finalDiff(render::Renderer& r, bool parallax) {
    core::FrameDesc d;
    d.width = 160;
    d.height = 90;
    d.quality.shadowMapSize = 512;
    d.quality.parallax = parallax;
    d.format = core::ImageFormat::Png;
    auto p = renderBoth(r, d);
    const auto& a = p.compute.stages.at(0).rgba8;
    const auto& b = p.hardware.stages.at(0).rgba8;
    EXPECT_EQ(a.size(), b.size());
    double sum = 0;
    std::size_t big = 0;
    for (std::size_t i = 0; i + 3 < std::min(a.size(), b.size()); i += 4) {
        int m = 0;
        for (int c = 0; c < 3; ++c) {
            int dd = std::abs(int(a[i + c]) - int(b[i + c]));
            sum += dd;
            m = std::max(m, dd);
        }
        big += m > 24;
    }
    double pixels = double(a.size() / 4);
    return {sum / (pixels * 3), double(big) / pixels};
}
}  // namespace

TEST(ComputeRaster, DefaultSceneFinalImageMatchesTheHardwarePath) {
    render::RendererOptions o;
    o.log = false;
    // llvmpipe's anisotropic filter takes another code path for explicit gradients in compute
    // than in fragment shaders (mean 3.5 levels apart on the normals, 0.13 without it); the
    // paths' own difference is what this test measures, so filter isotropically.
    o.maxAnisotropy = 1.0f;
    render::Renderer r(o);
    // Without relief mapping both paths sample with the same derivatives: nearly identical.
    auto flat = finalDiff(r, false);
    EXPECT_LT(flat.mean, 0.5);
    EXPECT_LT(flat.bigFraction, 0.005);
    // With it, both sample after the relief shift with the shifted UV's derivatives: the
    // hardware's implicit ones (quad differences that jump across relief steps), the compute
    // resolve the analytic ones plus the shift's difference across the same 2x2 quad. What is left
    // is where a quad's neighbour holds another surface (the hardware's helper pixel still
    // extrapolates this one). Measured at 160x90: mean 0.45 levels, 0.10 % of pixels off by more
    // than 24; with the analytic derivatives alone (before) 1.03 and 0.47 %.
    auto relief = finalDiff(r, true);
    EXPECT_LT(relief.mean, 0.7);
    EXPECT_LT(relief.bigFraction, 0.0025);
}

TEST(ComputeRaster, AutoPicksTheHardwareRasterWithout64BitAtomics) {
    auto dir = test::tempDir("craster_auto");
    auto r = test::makeRenderer(dir, {test::quad(1, 0.0f, {-5, -5}, {5, 5})});
    // llvmpipe has no GL_NV_shader_atomic_int64: auto must not take the two-pass compute path.
    auto info = r.info();
    EXPECT_TRUE(info.rasterAuto == "compute" || info.rasterAuto == "hardware") << info.rasterAuto;
    if (info.glRenderer.find("llvmpipe") != std::string::npos) {
        EXPECT_EQ(info.rasterAuto, "hardware");
    }
}

TEST(LevelOfDetail, AFarDenseMeshDrawsFewerTrianglesAndLooksTheSame) {
    auto dir = test::tempDir("lod_far");
    auto r = test::makeRenderer(dir, {test::quad(1, -1.0f, {-40, -40}, {40, 40}),
                                      test::uvSphere({0, 0, -25}, 1.0f, 256, 128)});
    auto d = test::cameraDesc({0, 0.5f, 0}, {0, 0, -25}, 128, 96);
    d.stages = {Stage::Normals, Stage::Final};
    d.quality.raster = Raster::Compute;
    d.quality.lodPixels = 0.0f;
    auto full = r.render(d);
    d.quality.lodPixels = 1.0f;
    auto lod = r.render(d);
    ASSERT_TRUE(full.ok() && lod.ok()) << full.error << lod.error;
    EXPECT_LT(lod.triangles * 4, full.triangles) << "the far sphere should drop to a coarse level";
    // Where both show the sphere, its normals agree: the coarse level is under half a pixel off.
    const auto& a = test::stageOf(full, Stage::Normals);
    const auto& b = test::stageOf(lod, Stage::Normals);
    double sum = 0;
    std::size_t n = 0;
    for (int y = 0; y < a.rawHeight; ++y)
        for (int x = 0; x < a.rawWidth; ++x) {
            float la = std::abs(test::rawAt(a, x, y, 0)) + std::abs(test::rawAt(a, x, y, 1));
            if (la == 0.0f) continue;
            for (int c = 0; c < 3; ++c)
                sum += std::abs(test::rawAt(a, x, y, c) - test::rawAt(b, x, y, c));
            n += 3;
        }
    ASSERT_GT(n, 0u);
    EXPECT_LT(sum / double(n), 0.02);
}
