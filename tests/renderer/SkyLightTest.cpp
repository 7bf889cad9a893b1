// The sky's light through the pipeline, against closed forms and quadratures: sky occlusion
// (renderer/passes/SkyVisibilityPass.h, sky_occlusion.glsl), the split-sum reflection
// (renderer/EnvBrdf.h), and supersampling (quality.supersample).
//
// Sky occlusion against the closed form: a ground point under a square roof in a uniform sky
// receives the sky less the roof's form factor. The diffuse stage under the roof, divided by the
// same stage with sky occlusion off, must be that ratio; off, the roof changes nothing
// (screen-space AO is not in the diffuse stage). Also the reflection stage: a mirror-like ground
// reflects less sky under the roof.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "renderer/EnvBrdf.h"
#include "renderer/FrameSetup.h"
#include "renderer/Renderer.h"
#include "renderer/SkyGpu.h"
#include "renderer/gpu/ShadingMath.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/GltfWriter.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using core::Stage;

namespace {

// What sky occlusion estimates for the same point: the sky's power in each of the renderer's
// directions (the uniform grey sky a renderer without skies gets), weighted by the cosine, kept
// where the ray towards the direction misses the roof.
double discreteVisibility(glm::dvec3 p, double a, double h, int directions) {
    const auto dirs = scene::sphereDirections(directions);
    const auto powers = scene::IrradianceIntegrator(scene::constantLatLong(glm::vec3(0.5f)),
                                                    scene::kIrradianceSourceWidth)
                            .directionPowers(dirs);
    double seen = 0.0, total = 0.0;
    for (std::size_t k = 0; k < dirs.size(); ++k) {
        const glm::dvec3 d(dirs[k]);
        if (d.y <= 0.0) continue;
        const double w = powers[k].y * d.y;
        total += w;
        const glm::dvec3 q = p + d * ((h - p.y) / d.y);
        if (!(std::abs(q.x) <= a && std::abs(q.z) <= a)) seen += w;
    }
    return seen / total;
}

// Cosine-weighted fraction of the hemisphere above p (normal +Y) that the square |x|, |z| <= a
// at height h hides (quadrature on a fine grid of directions).
double roofFormFactor(glm::dvec3 p, double a, double h) {
    const int nt = 1024, np = 1024;
    double hidden = 0.0, total = 0.0;
    for (int i = 0; i < nt; ++i) {
        const double theta = (i + 0.5) / nt * 0.5 * M_PI;
        const double w = std::cos(theta) * std::sin(theta);
        for (int j = 0; j < np; ++j) {
            const double phi = (j + 0.5) / np * 2.0 * M_PI;
            const glm::dvec3 d(std::sin(theta) * std::cos(phi), std::cos(theta),
                               std::sin(theta) * std::sin(phi));
            total += w;
            const double t = (h - p.y) / d.y;
            const glm::dvec3 q = p + d * t;
            if (std::abs(q.x) <= a && std::abs(q.z) <= a) hidden += w;
        }
    }
    return hidden / total;
}

// The pixel whose surface point lies nearest `want` (rows top-down).
glm::ivec2 pixelNearest(const core::FrameDesc& d, const core::StageImage& depth,
                        glm::vec3 want) {
    glm::ivec2 best(0);
    float bestDist = 1e30f;
    for (int y = 0; y < depth.rawHeight; ++y)
        for (int x = 0; x < depth.rawWidth; ++x) {
            if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
            const float dist = glm::length(test::worldAt(d, depth, x, y) - want);
            if (dist < bestDist) {
                bestDist = dist;
                best = {x, y};
            }
        }
    return best;
}

}  // namespace

TEST(SkyOcclusion, GroundUnderASquareRoofReceivesTheSkyLessTheRoofsFormFactor) {
    auto dir = test::tempDir("sky_occlusion_roof");
    // Ground 8 x 8 at y = 0; a roof 2 x 2 at y = 1 (a = h = 1: it hides 55 % of the
    // cosine-weighted sky of the point below its centre). The maps draw both sides.
    std::vector<test::TestMesh> meshes = {test::quad(1, 0.0f, {-4, -4}, {4, 4}),
                                          test::quad(1, 1.0f, {-1, -1}, {1, 1})};
    meshes[0].color = glm::vec3(0.8f);
    auto r = test::makeRenderer(dir, meshes);
    // Low under the roof's edge, looking at the ground below its centre and beyond.
    auto d = test::cameraDesc({0, 0.9f, 3.0f}, {0, 0, -0.5f}, 192, 128, 60.0f);
    d.light.intensity = 0.0f;  // the sky alone
    d.pointLights.count = 0;
    d.stages = {Stage::Depth, Stage::Diffuse};
    d.quality.skyOcclusionSize = 512;
    // The lookups start a texel and a half above the surface (skyOcclusionUniforms).
    scene::Bounds bounds;
    bounds.add({-4, 0, -4});
    bounds.add({4, 1, 4});
    const float offset = render::skyOcclusionUniforms(d.quality, bounds, {}, {}).params.y;
    ASSERT_LT(offset, 0.05f);
    const auto on = r.render(d);
    ASSERT_TRUE(on.ok()) << on.error;
    d.quality.skyOcclusion = false;
    const auto off = r.render(d);
    ASSERT_TRUE(off.ok()) << off.error;

    const auto& depth = test::stageOf(on, Stage::Depth);
    const struct {
        glm::vec3 at;
        const char* what;
    } points[] = {{{0, 0, 0}, "under the roof's centre"},
                  {{0, 0, 0.8f}, "under the roof, near its edge"},
                  {{0, 0, 2.0f}, "a roof's width beyond its edge"}};
    for (const auto& p : points) {
        const glm::ivec2 px = pixelNearest(d, depth, p.at);
        const glm::vec3 w = test::worldAt(d, depth, px.x, px.y);
        ASSERT_LT(glm::length(w - p.at), 0.06f) << p.what;
        const double exact = 1.0 - roofFormFactor(glm::dvec3(w), 1.0, 1.0);
        const double discrete =
            discreteVisibility(glm::dvec3(w) + glm::dvec3(0, offset, 0), 1.0, 1.0, 64);
        const float dOn = test::rawAt(test::stageOf(on, Stage::Diffuse), px.x, px.y, 1);
        const float dOff = test::rawAt(test::stageOf(off, Stage::Diffuse), px.x, px.y, 1);
        ASSERT_GT(dOff, 0.0f) << p.what;
        RecordProperty(std::string(p.what), std::to_string(dOn / dOff));
        // The maps and their lookups: what the 64 directions can say, to the filter's softening.
        EXPECT_NEAR(dOn / dOff, discrete, 0.03)
            << p.what << " at " << w.x << "," << w.y << "," << w.z;
        // The directions themselves: ~32 above the ground, each up to ~6 % of the cosine-
        // weighted sky, so the roof's edge falls between directions by up to about 0.1.
        EXPECT_NEAR(dOn / dOff, exact, 0.1) << p.what;
    }
    // Off, the ground's diffuse is the open sky's everywhere (up to the map's interpolation).
    const auto& dOffStage = test::stageOf(off, Stage::Diffuse);
    const glm::ivec2 c = pixelNearest(d, depth, {0, 0, 0}), far = pixelNearest(d, depth, {0, 0, 2});
    EXPECT_NEAR(test::rawAt(dOffStage, c.x, c.y, 1), test::rawAt(dOffStage, far.x, far.y, 1),
                0.01 * test::rawAt(dOffStage, far.x, far.y, 1));
}

TEST(SkyOcclusion, TheMapsAreDrawnOnceAndFewerDirectionsStillApproximateTheRoof) {
    auto dir = test::tempDir("sky_occlusion_reuse");
    std::vector<test::TestMesh> meshes = {test::quad(1, 0.0f, {-20, -20}, {20, 20}),
                                          test::quad(1, 1.0f, {-1, -1}, {1, 1})};
    auto r = test::makeRenderer(dir, meshes);
    auto d = test::cameraDesc({0, 0.45f, 3.2f}, {0, 0, -0.5f}, 48, 32, 60.0f);
    d.light.intensity = 0.0f;
    d.pointLights.count = 0;
    d.stages = {Stage::Depth, Stage::Diffuse};
    auto passNamed = [](const core::FrameImage& f, const std::string& name) {
        for (const auto& p : f.passes)
            if (p.name == name) return true;
        return false;
    };
    const auto first = r.render(d);
    ASSERT_TRUE(first.ok()) << first.error;
    EXPECT_TRUE(passNamed(first, "sky_visibility"));
    EXPECT_TRUE(passNamed(first, "sky_occlusion"));
    // A new camera reuses the maps (they depend on the scene and the directions alone).
    d.camera->eye = {0.3f, 0.5f, 3.0f};
    const auto second = r.render(d);
    ASSERT_TRUE(second.ok()) << second.error;
    EXPECT_FALSE(passNamed(second, "sky_visibility"));
    // 16 directions: coarser, but still darker under the roof than beyond it.
    d.quality.skyOcclusionDirections = 16;
    const auto coarse = r.render(d);
    ASSERT_TRUE(coarse.ok()) << coarse.error;
    EXPECT_TRUE(passNamed(coarse, "sky_visibility"));
    const auto& depth = test::stageOf(coarse, Stage::Depth);
    const auto& diff = test::stageOf(coarse, Stage::Diffuse);
    const glm::ivec2 c = pixelNearest(d, depth, {0, 0, 0}), far = pixelNearest(d, depth, {0, 0, 2});
    EXPECT_LT(test::rawAt(diff, c.x, c.y, 1), 0.65f * test::rawAt(diff, far.x, far.y, 1));
}

// quality.supersample = 2 renders at twice the size and filters down: the frame and every raw
// stage come back at the asked size, and equal the 2x-size frame box-filtered (the same render;
// the final pass averages before the sRGB curve, so within a couple of 8-bit levels), on both
// screen-pass paths (the fragment one flips rows by the output height).
TEST(Supersample, TwiceTheSizeFilteredDownIsWhatComesBackAtTheAskedSize) {
    auto dir = test::tempDir("supersample");
    std::vector<test::TestMesh> meshes = {test::quad(1, 0.0f, {-4, -4}, {4, 4}),
                                          test::uvSphere({0, 0.6f, 0}, 0.5f, 48, 24)};
    auto r = test::makeRenderer(dir, meshes);
    auto d = test::cameraDesc({1.5f, 1.2f, 2.5f}, {0, 0.4f, 0}, 48, 32, 50.0f);
    d.pointLights.count = 0;
    d.stages = {Stage::Depth, Stage::Diffuse, Stage::Final};
    auto big = d;
    big.width *= 2;
    big.height *= 2;
    const auto ref = r.render(big);
    ASSERT_TRUE(ref.ok()) << ref.error;
    for (bool compute : {true, false}) {
        auto s = d;
        s.quality.supersample = 2;
        s.quality.computePasses = compute;
        const auto f = r.render(s);
        ASSERT_TRUE(f.ok()) << f.error;
        const char* path = compute ? "compute" : "fragment";
        for (const auto& img : f.stages) {
            EXPECT_EQ(img.width, d.width) << path;
            EXPECT_EQ(img.height, d.height) << path;
            EXPECT_EQ(img.rawWidth, d.width) << path;
            EXPECT_EQ(img.rawHeight, d.height) << path;
        }
        // The final and a lit stage's 8-bit view are filtered alike: the mean of the rendered
        // pixels' display-linear colour, then the sRGB curve; so the 2x frame's pixels, decoded,
        // box-filtered and encoded again, within rounding (averaging the encoded values instead
        // was up to 33 levels off).
        auto decode = [](std::uint8_t v) { return gpu::srgbToLinear(float(v) / 255.0f); };
        auto worstAgainstFilteredRef = [&](Stage st) {
            const auto& got = test::stageOf(f, st).rgba8;
            const auto& twice = test::stageOf(ref, st).rgba8;
            int worst = 0;
            for (int y = 0; y < d.height; ++y)
                for (int x = 0; x < d.width; ++x)
                    for (int c = 0; c < 3; ++c) {
                        float box = 0.0f;
                        for (int j = 0; j < 2; ++j)
                            for (int i = 0; i < 2; ++i)
                                box += decode(
                                    twice[((std::size_t(2 * y + j) * big.width) + 2 * x + i) * 4 +
                                          c]);
                        const int want = int(std::lround(255.0f * gpu::linearToSrgb(box / 4.0f)));
                        const int have = got[(std::size_t(y) * d.width + x) * 4 + c];
                        worst = std::max(worst, std::abs(have - want));
                    }
            return worst;
        };
        EXPECT_LE(worstAgainstFilteredRef(Stage::Final), 2) << path;
        EXPECT_LE(worstAgainstFilteredRef(Stage::Diffuse), 2) << path;
        // Raw stages: colour box-filtered, depth the sample nearest the pixel's centre.
        const auto& dif = test::stageOf(f, Stage::Diffuse);
        const auto& difRef = test::stageOf(ref, Stage::Diffuse);
        const auto& dep = test::stageOf(f, Stage::Depth);
        const auto& depRef = test::stageOf(ref, Stage::Depth);
        for (int y = 0; y < d.height; ++y)
            for (int x = 0; x < d.width; ++x) {
                float box = 0.0f;
                for (int j = 0; j < 2; ++j)
                    for (int i = 0; i < 2; ++i) box += test::rawAt(difRef, 2 * x + i, 2 * y + j, 1);
                EXPECT_NEAR(test::rawAt(dif, x, y, 1), box / 4.0f, 1e-3f + 1e-3f * box) << path;
                EXPECT_EQ(test::rawAt(dep, x, y, 0), test::rawAt(depRef, 2 * x + 1, 2 * y + 1, 0))
                    << path;
            }
    }
}

// The reflection stage of an open ground in a uniform sky of radiance 1 is the specular lobe's
// directional albedo, F0 A + B: the integral of the shared cookTorrance over the hemisphere, here
// by its definition (render::specularAlbedoByQuadrature).
TEST(Reflection, AnOpenGroundInAUniformSkyReflectsTheLobesDirectionalAlbedo) {
    auto dir = test::tempDir("reflection_albedo");
    for (float rough : {0.15f, 0.3f, 0.6f}) {
        std::vector<test::TestMesh> meshes = {test::quad(1, 0.0f, {-30, -30}, {30, 30})};
        meshes[0].roughness = rough;
        const auto sub = dir / ("r" + std::to_string(int(rough * 100)));
        std::filesystem::create_directories(sub);
        auto r = test::makeRenderer(sub, meshes);
        auto d = test::cameraDesc({0, 2.0f, 2.0f}, {0, 0, 0}, 32, 32, 10.0f);
        d.light.intensity = 0.0f;
        d.pointLights.count = 0;
        d.stages = {Stage::Normals, Stage::Reflection};
        const auto f = r.render(d);
        ASSERT_TRUE(f.ok()) << f.error;
        // The grey sky of a renderer without skies: radiance 0.5 everywhere.
        const float got = test::rawAt(test::stageOf(f, Stage::Reflection), 16, 16, 1) / 0.5f;
        // The roughness the G-buffer holds (the normals' w), as the stage reads it; the camera
        // looks down at 45 degrees (N.V = cos 45).
        const float m = test::rawAt(test::stageOf(f, Stage::Normals), 16, 16, 3);
        ASSERT_GT(m, 0.0f);
        const double want =
            render::specularAlbedoByQuadrature(std::sqrt(0.5f), m, gpu::kDielectricF0);
        RecordProperty("albedo_" + std::to_string(rough), std::to_string(got));
        EXPECT_NEAR(got, want, 0.04 * want + 0.002) << "roughness " << rough;
    }
}

// RendererOptions::warmUp (what `bodhi serve` uses): the per-scene maps and the default light's
// shadow map are drawn at start, so the first frame a client asks for reuses both.
TEST(SkyOcclusion, AWarmedUpRendererDrawsNoPerSceneMapsInItsFirstFrame) {
    auto dir = test::tempDir("sky_occlusion_warm");
    render::RendererOptions o;
    o.scenePath = test::writeScene(
        dir, "scene",
        {test::quad(1, 0.0f, {-4, -4}, {4, 4}), test::quad(1, 1.0f, {-1, -1}, {1, 1})});
    o.assetDir = dir.string();
    o.log = false;
    o.warmUp = true;
    render::Renderer r(o);
    core::FrameDesc d;  // a client's default frame, at its own size
    d.width = 96;
    d.height = 64;
    const auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    for (const auto& p : f.passes) {
        EXPECT_NE(p.name, "sky_visibility");
        EXPECT_NE(p.name, "shadow_moments");
    }
    bool occlusion = false;
    for (const auto& p : f.passes) occlusion |= p.name == "sky_occlusion";
    EXPECT_TRUE(occlusion);
}

// With sky occlusion on, the sky's light in diffuse and reflection is already occluded by the
// scene; SSAO darkening it again counted the same occlusion twice (docs/accuracy.md, "Sky
// occlusion and SSAO": 1080p SSIM against the path tracer 0.925 with both, 0.937 with one). So
// the final frame neither runs nor applies SSAO, whatever its knobs, while the ssao stage still
// comes back when asked for; with sky occlusion off, SSAO darkens the final's crease as before.
TEST(SkyOcclusion, TheFinalOccludesTheSkysLightOnceNotAlsoBySsao) {
    auto dir = test::tempDir("sky_occlusion_once");
    // A floor and a wall meeting it at z = -2: a crease SSAO darkens.
    auto r = test::makeRenderer(
        dir, {test::quad(1, 0.0f, {-5, -5}, {5, 5}), test::quad(2, -2.0f, {-5, 0}, {5, 5})});
    auto d = test::cameraDesc({0, 1.0f, 1.5f}, {0, 0.3f, -2.0f}, 96, 72, 60.0f);
    d.light.intensity = 0.0f;  // the sky alone: all of the floor's light is ambient
    d.pointLights.count = 0;
    d.stages = {Stage::Final, Stage::Depth};
    d.format = core::ImageFormat::Exr;
    auto renderWith = [&](bool sky, float radius, bool askSsao) {
        core::FrameDesc e = d;
        e.quality.skyOcclusion = sky;
        e.quality.ssaoRadius = radius;
        if (askSsao) e.stages.push_back(Stage::Ssao);
        auto f = r.render(e);
        EXPECT_TRUE(f.ok()) << f.error;
        return f;
    };
    auto ran = [](const core::FrameImage& f, const std::string& name) {
        for (const auto& p : f.passes)
            if (p.name == name) return true;
        return false;
    };
    // The crease's mean final luminance (the floor within 0.15 of the wall).
    auto crease = [&](const core::FrameImage& f) {
        const auto& depth = test::stageOf(f, Stage::Depth);
        const auto& fin = test::stageOf(f, Stage::Final);
        double sum = 0.0;
        int n = 0;
        for (int y = 0; y < depth.rawHeight; ++y)
            for (int x = 0; x < depth.rawWidth; ++x) {
                if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
                const glm::vec3 p = test::worldAt(d, depth, x, y);
                if (p.y > 0.05f || p.z > -1.85f) continue;
                sum += test::rawAt(fin, x, y, 1);
                ++n;
            }
        EXPECT_GT(n, 20);
        return n > 0 ? sum / n : 0.0;
    };

    const auto on = renderWith(true, 0.5f, false);
    EXPECT_FALSE(ran(on, "ssao_raw"));
    EXPECT_FALSE(ran(on, "ssao"));
    EXPECT_TRUE(ran(on, "sky_occlusion"));
    // SSAO's knobs do not reach the final, and asking for its stage runs it without changing
    // the final.
    const auto wide = renderWith(true, 2.0f, true);
    EXPECT_TRUE(ran(wide, "ssao"));
    const auto& a = test::stageOf(on, Stage::Final).rgba32f;
    const auto& b = test::stageOf(wide, Stage::Final).rgba32f;
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(a == b) << "SSAO changed the final with sky occlusion on";
    // The stage itself still sees the crease.
    const auto& ao = test::stageOf(wide, Stage::Ssao);
    double minAo = 1.0;
    for (int i = 0; i < ao.rawWidth * ao.rawHeight; ++i)
        minAo = std::min(minAo, double(ao.rgba32f[std::size_t(i) * 4]));
    EXPECT_LT(minAo, 0.85);

    // Off, SSAO is the ambient's occlusion: a wide radius darkens the crease in the final.
    const auto offNarrow = renderWith(false, 0.01f, false);
    const auto offWide = renderWith(false, 0.5f, false);
    EXPECT_TRUE(ran(offWide, "ssao"));
    const double narrow = crease(offNarrow), wideC = crease(offWide);
    RecordProperty("crease_off_narrow", std::to_string(narrow));
    RecordProperty("crease_off_wide", std::to_string(wideC));
    EXPECT_LT(wideC, 0.95 * narrow);
    // On, the crease is darkened by the sky maps instead (the wall hides half the sky).
    EXPECT_LT(crease(on), 0.95 * narrow);
}

// quality.sky_occlusion_scale: traced at one pixel in 2x2 (the default) and rebuilt by
// sky_occlusion_up.glsl, the diffuse stage of the default scene (the dragon's silhouettes,
// coils and scales over relief-mapped bricks) keeps to the one traced at every pixel: the
// share of pixels off by more than 10% of the stage's mean level, and the mean difference, are
// small. An upsample without the depth and normal weights (bilinear across silhouettes), or one
// that weighs by the wrong traced pixel, fails the first bound.
TEST(SkyOcclusion, TracedAtOnePixelInFourTheDiffuseStageKeepsToTheOneTracedAtEvery) {
    render::RendererOptions o;
    o.log = false;
    render::Renderer r(o);
    core::FrameDesc d;
    d.width = 320;
    d.height = 180;
    d.stages = {Stage::Depth, Stage::Diffuse};
    d.format = core::ImageFormat::Exr;
    d.quality.shadowMapSize = 1024;
    auto diffuseAt = [&](int scale) {
        d.quality.skyOcclusionScale = scale;
        auto f = r.render(d);
        EXPECT_TRUE(f.ok()) << f.error;
        return f;
    };
    const auto full = diffuseAt(1), half = diffuseAt(2), quarter = diffuseAt(4);
    auto ran = [](const core::FrameImage& f, const std::string& name) {
        for (const auto& p : f.passes)
            if (p.name == name) return true;
        return false;
    };
    // At scale 1 the traced texture is the sky occlusion: no up pass; and none with it off.
    EXPECT_FALSE(ran(full, "sky_occlusion_up"));
    EXPECT_TRUE(ran(half, "sky_occlusion_up"));
    d.quality.skyOcclusion = false;
    EXPECT_FALSE(ran(diffuseAt(2), "sky_occlusion_up"));
    d.quality.skyOcclusion = true;
    // Differences against the full-resolution stage's mean level (dark pixels would make a
    // per-pixel ratio meaningless).
    auto compare = [&](const core::FrameImage& f) {
        const auto& a = test::stageOf(full, Stage::Diffuse);
        const auto& b = test::stageOf(f, Stage::Diffuse);
        const auto& depth = test::stageOf(full, Stage::Depth);
        auto level = [](const core::StageImage& s, int x, int y) {
            return double(test::rawAt(s, x, y, 0)) + test::rawAt(s, x, y, 1) + test::rawAt(s, x, y, 2);
        };
        std::size_t surface = 0, off = 0;
        double sum = 0.0, diffSum = 0.0;
        for (int y = 0; y < a.rawHeight; ++y)
            for (int x = 0; x < a.rawWidth; ++x)
                if (test::rawAt(depth, x, y, 0) < 1.0f) sum += level(a, x, y), ++surface;
        const double mean = sum / double(std::max<std::size_t>(surface, 1));
        for (int y = 0; y < a.rawHeight; ++y)
            for (int x = 0; x < a.rawWidth; ++x) {
                if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
                const double gap = std::abs(level(b, x, y) - level(a, x, y)) / mean;
                diffSum += gap;
                off += gap > 0.1;
            }
        return std::pair{double(off) / double(std::max<std::size_t>(surface, 1)),
                         diffSum / double(std::max<std::size_t>(surface, 1))};
    };
    const auto [halfOff, halfMean] = compare(half);
    const auto [quarterOff, quarterMean] = compare(quarter);
    RecordProperty("scale2_off", std::to_string(halfOff));
    RecordProperty("scale2_mean", std::to_string(halfMean));
    RecordProperty("scale4_off", std::to_string(quarterOff));
    std::printf("sky occlusion scale 2: %.4f of pixels off by > 10%% of the mean level, mean %.4f; scale 4: %.4f, %.4f\n",
                halfOff, halfMean, quarterOff, quarterMean);
    // Measured on llvmpipe: 0.035 / 0.018 at scale 2 and 0.085 at 4. Without the depth and
    // normal weights 0.049 / 0.022 and 0.109; weights read at the wrong traced pixel 0.047 / 0.023.
    EXPECT_LT(halfOff, 0.04);
    EXPECT_LT(halfMean, 0.02);
    EXPECT_LT(quarterOff, 0.1);
    // It did run at the lower scale: not the same image.
    EXPECT_GT(halfMean, 0.0);
}
