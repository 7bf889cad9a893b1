// GPU behaviour on whatever EGL device the machine has (llvmpipe here and in CI), at small sizes.
// Each test renders scenes it builds itself and asserts on the raw float buffers (EXR path).
#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include <cmath>

#include "codec/ImageCodec.h"
#include "renderer/Renderer.h"
#include "renderer/SkyGpu.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/Gl.h"
#include "renderer/gpu/ShadingMath.h"
#include "renderer/gpu/Shared.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using core::Stage;

namespace {

using test::makeRenderer;

void expectAllFinite(const core::FrameImage& f, const std::string& what) {
    ASSERT_TRUE(f.ok()) << f.error;
    for (const auto& s : f.stages) {
        ASSERT_FALSE(s.rgba32f.empty());
        std::size_t bad = 0;
        for (float v : s.rgba32f) bad += !std::isfinite(v);
        EXPECT_EQ(bad, 0u) << what << ": stage " << core::stageName(s.stage);
    }
}

std::vector<Stage> allStages() {
    std::vector<Stage> v;
    for (std::size_t i = 0; i < core::kStageCount; ++i) v.push_back(Stage(i));
    return v;
}

}  // namespace

TEST(EglContext, CreatesA45CoreContextAndReportsTheDevice) {
    gl::EglContext ctx;
    GLint major = 0, minor = 0, mask = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &mask);
    EXPECT_GE(major * 10 + minor, 45);
    EXPECT_TRUE(mask & GL_CONTEXT_CORE_PROFILE_BIT);
    EXPECT_FALSE(ctx.describe().empty());
    EXPECT_FALSE(gl::EglContext::listDevices().empty());
}

TEST(EglContext, OutOfRangeGpuIndexSaysWhatExists) {
    try {
        gl::EglContext ctx(999);
        FAIL() << "expected an error";
    } catch (const gl::EglError& e) {
        EXPECT_NE(std::string(e.what()).find("--gpu 999"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("device(s) exist"), std::string::npos) << e.what();
    }
}

TEST(Render, DepthIsInRangeAndANearerObjectHasSmallerDepth) {
    auto dir = test::tempDir("depth");
    // Near quad over the left half, far wall behind everything.
    auto r = makeRenderer(
        dir, {test::quad(2, -3.0f, {-5, -5}, {0, 5}), test::quad(2, -6.0f, {-20, -20}, {20, 20})});
    auto d = test::cameraDesc({0, 0, 0}, {0, 0, -1}, 64, 64);
    d.stages = {Stage::Depth};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& depth = test::stageOf(f, Stage::Depth);
    for (float v : depth.rgba32f) ASSERT_TRUE(std::isfinite(v));
    float left = test::rawAt(depth, 10, 32, 0), right = test::rawAt(depth, 54, 32, 0);
    EXPECT_GT(left, 0.0f);
    EXPECT_LT(right, 1.0f);
    EXPECT_LT(left, right);
    // Linear view depth (G) matches the geometry.
    EXPECT_NEAR(test::rawAt(depth, 10, 32, 1), 3.0f, 0.01f);
    EXPECT_NEAR(test::rawAt(depth, 54, 32, 1), 6.0f, 0.02f);
}

TEST(Render, UnitSphereCoversTheExpectedPixelCount) {
    auto dir = test::tempDir("sphere");
    auto r = makeRenderer(dir, {test::uvSphere({0, 0, 0}, 1.0f)});
    const float dist = 5.0f, fov = 40.0f;
    const int n = 256;
    auto d = test::cameraDesc({0, 0, dist}, {0, 0, 0}, n, n, fov);
    d.stages = {Stage::Depth};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& depth = test::stageOf(f, Stage::Depth);
    std::size_t covered = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) covered += test::rawAt(depth, x, y, 0) < 1.0f;
    // The silhouette is a cone of half-angle asin(r/d); its image is a disk of radius
    // tan(asin(r/d)) / tan(fov/2) half-heights.
    double a = std::asin(1.0 / dist);
    double rad = std::tan(a) / std::tan(glm::radians(fov / 2)) * (n / 2.0);
    double expected = 3.14159265 * rad * rad;
    EXPECT_NEAR(double(covered), expected, 0.02 * expected) << covered << " vs " << expected;
}

TEST(Render, NormalsAreUnitLengthAndFinite) {
    auto dir = test::tempDir("normals");
    auto r = makeRenderer(
        dir, {test::uvSphere({0, 0, 0}, 1.0f, 48, 24), test::quad(1, -1.0f, {-4, -4}, {4, 4})});
    auto d = test::cameraDesc({2.5f, 1.5f, 3.0f}, {0, 0, 0}, 96, 64);
    d.stages = {Stage::Depth, Stage::Normals};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& depth = test::stageOf(f, Stage::Depth);
    const auto& nrm = test::stageOf(f, Stage::Normals);
    int geometry = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) {
            if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
            ++geometry;
            glm::vec3 n(test::rawAt(nrm, x, y, 0), test::rawAt(nrm, x, y, 1),
                        test::rawAt(nrm, x, y, 2));
            ASSERT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z));
            ASSERT_NEAR(glm::length(n), 1.0f, 2e-3f) << x << "," << y;  // fp16 storage
        }
    EXPECT_GT(geometry, 2000);
}

TEST(Render, ComputeAndFragmentVariantsAgree) {
    auto dir = test::tempDir("variants");
    auto r = makeRenderer(
        dir, {test::uvSphere({0, 0.5f, 0}, 0.5f, 48, 24), test::quad(1, 0.0f, {-3, -3}, {3, 3})});
    auto d = test::cameraDesc({2, 1.5f, 2.5f}, {0, 0.3f, 0}, 80, 48);
    d.stages = allStages();
    d.format = core::ImageFormat::Png;
    auto a = r.render(d);
    d.quality.computePasses = false;
    auto b = r.render(d);
    ASSERT_TRUE(a.ok() && b.ok()) << a.error << b.error;
    for (std::size_t s = 0; s < a.stages.size(); ++s) {
        double diff = 0;
        for (std::size_t i = 0; i < a.stages[s].rgba8.size(); ++i)
            diff += std::abs(int(a.stages[s].rgba8[i]) - int(b.stages[s].rgba8[i]));
        EXPECT_LT(diff / a.stages[s].rgba8.size(), 0.5) << core::stageName(a.stages[s].stage);
    }
}

// The frame's GPU total against an independent clock: a timestamp span the test records itself
// around the whole render() call, on the same context. Timed pass by pass or as one span, the
// total is GPU time spent inside that frame (never more than the span around it) and most of it:
// the span adds only the GPU's idle time while the CPU submits and reads back, which on llvmpipe
// (timestamps taken as the commands execute) is about 1 % and on a discrete GPU at this small size
// should stay well under the 40 % allowed. A total that counted a pass twice, added the frame
// span to the passes, or kept only some passes (the last one alone is about 45 % here) fails.
TEST(Render, TheFrameGpuTotalLiesWithinATimerSpanAroundTheWholeFrame) {
    auto dir = test::tempDir("passtimes");
    auto r = makeRenderer(
        dir, {test::uvSphere({0, 0.5f, 0}, 0.5f, 48, 24), test::quad(1, 0.0f, {-2, -2}, {2, 2})});
    auto d = test::cameraDesc({0, 1.5f, 2}, {0, 0, 0}, 160, 96);
    gl::GpuTimer outer;
    auto timed = [&](bool detailed) {
        d.timePasses = detailed;
        outer.begin("around");
        auto f = r.render(d);
        outer.end();
        const double around = outer.collect().back().second;
        outer.detach();
        return std::pair{f, around};
    };
    timed(true);  // warm-up: programs, scene upload, sky maps
    for (bool detailed : {true, false, true}) {
        const auto [f, around] = timed(detailed);
        ASSERT_TRUE(f.ok()) << f.error;
        EXPECT_EQ(f.passes.empty(), !detailed);
        EXPECT_GT(f.gpuTotalMs, 0.0);
        EXPECT_LE(f.gpuTotalMs, around * 1.01 + 0.05) << "detailed " << detailed;
        EXPECT_GE(f.gpuTotalMs, around * 0.6) << "detailed " << detailed;
        bool final = false;
        for (const auto& p : f.passes) {
            final = final || p.name == "final";
            EXPECT_LE(p.gpuMs, f.gpuTotalMs) << p.name;
        }
        EXPECT_EQ(final, detailed);
        std::printf("detailed %d: total %.3f ms, span around the frame %.3f ms\n", int(detailed),
                    f.gpuTotalMs, around);
    }
}

TEST(Render, ShadowMomentsAreReusedAcrossCameraMovesAndRedoneWhenTheLightMoves) {
    auto dir = test::tempDir("moments");
    std::vector<test::TestMesh> meshes = {test::uvSphere({0, 0.5f, 0}, 0.5f, 32, 16),
                                          test::quad(1, 0.0f, {-3, -3}, {3, 3})};
    auto r = makeRenderer(dir, meshes);
    auto ran = [](const core::FrameImage& f, const std::string& pass) {
        for (const auto& p : f.passes)
            if (p.name == pass) return true;
        return false;
    };
    auto a = test::cameraDesc({2, 1.5f, 2.5f}, {0, 0.3f, 0}, 64, 40);
    a.stages = {Stage::Shadow};
    auto b = a;
    b.camera->eye = {-2.5f, 1.0f, 2.0f};
    ASSERT_TRUE(ran(r.render(a), "shadow_moments"));
    auto fb = r.render(b);
    EXPECT_FALSE(ran(fb, "shadow_moments")) << "a camera move must not redraw the shadow map";
    // The filter decides the moments' format and formula, EVSM's exponent its warp. (Checked
    // before a second renderer exists: the last one created holds the thread's GL context.)
    auto e = b;
    e.quality.shadowFilter = core::ShadowFilter::Evsm;
    auto fe = r.render(e);
    ASSERT_TRUE(fe.ok()) << fe.error;
    EXPECT_TRUE(ran(fe, "shadow_moments")) << "a filter change must redraw it";
    e.quality.evsmExponent = 20.0f;
    EXPECT_TRUE(ran(r.render(e), "shadow_moments")) << "an EVSM exponent change must redraw it";
    auto fv = r.render(b);
    ASSERT_TRUE(fv.ok()) << fv.error;
    EXPECT_TRUE(ran(fv, "shadow_moments")) << "back to VSM must redraw it";
    auto bx = b;
    bx.quality.evsmExponent = 30.0f;
    auto fx = r.render(bx);
    EXPECT_FALSE(ran(fx, "shadow_moments")) << "VSM does not read the exponent";
    EXPECT_EQ(fx.stages[0].rgba32f, fb.stages[0].rgba32f) << "VSM after EVSM must be VSM again";
    // The reused map gives exactly what a fresh renderer computes for that frame.
    auto fresh = makeRenderer(test::tempDir("moments2"), meshes);
    auto fb2 = fresh.render(b);
    ASSERT_TRUE(fb.ok() && fb2.ok());
    EXPECT_EQ(fb.stages[0].rgba32f, fb2.stages[0].rgba32f);
    b.light.direction = {0.2f, -1.0f, 0.1f};
    EXPECT_TRUE(ran(r.render(b), "shadow_moments")) << "a light move must redraw it";
    b.quality.shadowMapSize = 256;
    EXPECT_TRUE(ran(r.render(b), "shadow_moments")) << "a size change must redraw it";
}

TEST(Render, PointLightsThroughTiledCullingLightTheComposite) {
    // The light count is a GPU-side parameter: 0 -> 12 -> 1000 lights must add light (a culling
    // bug that drops every light, or a stale count, would leave the composite unchanged).
    auto dir = test::tempDir("lights");
    auto r = makeRenderer(
        dir, {test::uvSphere({0, 0.5f, 0}, 0.5f, 32, 16), test::quad(1, 0.0f, {-3, -3}, {3, 3})});
    auto mean = [&](int count) {
        auto d = test::cameraDesc({2, 1.5f, 2.5f}, {0, 0.3f, 0}, 80, 48);
        d.stages = {Stage::Composite};
        d.light.intensity = 0.0f;  // isolate the point lights from the sun
        d.pointLights.count = count;
        auto f = r.render(d);
        EXPECT_TRUE(f.ok()) << f.error;
        double sum = 0;
        for (float v : f.stages[0].rgba32f) {
            EXPECT_TRUE(std::isfinite(v));
            sum += v;
        }
        return sum / double(f.stages[0].rgba32f.size());
    };
    double none = mean(0), twelve = mean(12), many = mean(1000);
    EXPECT_GT(twelve, none * 1.05) << none << " " << twelve;
    EXPECT_GT(many, twelve) << twelve << " " << many;
}

namespace {
// scene::sphereDirections(n) as the probe buffer's vec4s.
std::vector<glm::vec4> sphereDirections(int n) {
    std::vector<glm::vec4> dirs;
    for (const glm::vec3& d : scene::sphereDirections(n)) dirs.emplace_back(d, 0.0f);
    return dirs;
}
// A w x h lat-long sky whose texel holds radiance(its centre's direction).
template <typename F>
scene::LatLong latLongOf(int w, int h, F radiance) {
    scene::LatLong env = scene::constantLatLong(glm::vec3(0), w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            env.texels[std::size_t(y) * w + x] =
                radiance(scene::latLongUvToDir({(x + 0.5f) / w, (y + 0.5f) / h}));
    return env;
}
// Runs `lookup` (GLSL: an expression of the vec3 `dir`) on the GPU for each direction, with
// `texture` bound at `unit`; returns the results in rgb.
std::vector<glm::vec4> probeDirections(const char* name, const std::string& lookup, GLuint unit,
                                       GLuint texture, const std::vector<glm::vec4>& dirs) {
    auto buf = gl::Buffer::create(dirs.size() * 16, dirs.data());
    auto prog = gl::Program::computeFromText(name, R"(
        layout(local_size_x = 64) in;
        layout(std430, binding = 0) buffer Dirs { vec4 d[]; };
        void main() {
            uint i = gl_GlobalInvocationID.x;
            if (i >= uint(d.length())) return;
            vec3 dir = d[i].xyz;
            d[i].rgb = )" + lookup + R"(;
        }
    )");
    prog.use();
    glBindTextureUnit(unit, texture);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, buf.get());
    glDispatchCompute(GLuint((dirs.size() + 63) / 64), 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<glm::vec4> got(dirs.size());
    glGetNamedBufferSubData(buf.get(), 0, GLsizeiptr(got.size() * 16), got.data());
    return got;
}
}  // namespace

TEST(Render, CubeMapSamplesMatchTheLatLongMapInEveryDirection) {
    // Round trip through the GPU pins the orientation: a lat-long map whose colour encodes its own
    // direction, turned into a cube map, sampled by a shader at known directions.
    gl::EglContext ctx;
    auto prefilter = gl::Program::compute("sky_prefilter.comp");
    const scene::LatLong env = latLongOf(256, 128, [](glm::vec3 d) { return d * 0.5f + 0.5f; });
    auto sky = render::uploadSky(env, prefilter, 64);
    const std::vector<glm::vec4> dirs = sphereDirections(64);
    const auto got = probeDirections("cube_probe", "textureLod(tSky, dir, 0.0).rgb", gpu::kTexSky,
                                     sky.cube.get(), dirs);
    for (std::size_t i = 0; i < dirs.size(); ++i) {
        glm::vec3 want = glm::vec3(dirs[i]) * 0.5f + 0.5f;
        EXPECT_LT(glm::length(glm::vec3(got[i]) - want), 0.03f) << "direction " << i;
    }
}

namespace {
// The sky over the GGX lobe of alpha about r with N = V = r, weighted by N.L, by brute force over
// every texel of the lat-long map (what sky_prefilter.comp estimates by importance sampling).
glm::vec3 bruteForceSkyOverLobe(const scene::LatLong& env, glm::vec3 r, float alpha) {
    glm::dvec3 sum(0.0);
    double weight = 0.0;
    for (int y = 0; y < env.height; ++y)
        for (int x = 0; x < env.width; ++x) {
            const glm::vec3 l = scene::latLongUvToDir({(x + 0.5f) / env.width, (y + 0.5f) / env.height});
            const float nl = glm::dot(r, l);
            if (nl <= 0.0f) continue;
            const double solidAngle = std::sin(M_PI * (y + 0.5) / env.height);
            const double w = gpu::ggxD(glm::dot(r, glm::normalize(r + l)), alpha) * nl * solidAngle;
            sum += glm::dvec3(env.texels[std::size_t(y) * env.width + x]) * w;
            weight += w;
        }
    return glm::vec3(sum / weight);
}
}  // namespace

TEST(Render, EachLevelOfTheReflectionCubeIsTheSkyOverItsGgxLobe) {
    // A sky with a disc 67 times as bright as the rest, 14 degrees across, and a horizon
    // gradient: each level of the cube, probed over the sphere, against the brute-force integral
    // over that level's lobe. The filtered importance sampling's blur lets a little of the disc
    // into directions that face away from it (the worst errors, at the narrowest lobe); a plain
    // box-filtered mip chain keeps the disc far too sharp (errors of several times).
    gl::EglContext ctx;
    auto prefilter = gl::Program::compute("sky_prefilter.comp");
    const glm::vec3 sun = glm::normalize(glm::vec3(0.3f, 0.5f, -0.8f));
    const scene::LatLong env = latLongOf(256, 128, [&](glm::vec3 d) {
        const float disc = glm::dot(d, sun) > 0.97f ? 20.0f : 0.0f;
        return glm::vec3(0.2f + 0.3f * std::max(d.y, 0.0f), 0.3f, 0.4f - 0.2f * d.x) + disc;
    });
    const auto t0 = std::chrono::steady_clock::now();
    auto sky = render::uploadSky(env, prefilter);
    glFinish();
    const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - t0;
    RecordProperty("upload_ms", std::to_string(took.count()));
    std::vector<glm::vec4> dirs = {glm::vec4(sun, 0)};
    for (const auto& d : sphereDirections(40)) dirs.push_back(d);
    for (auto& d : dirs) d = glm::vec4(glm::normalize(glm::vec3(d)), 0);
    for (int level = 1; level < gpu::kSpecularCubeLevels; ++level) {
        const float alpha = gpu::specularCubeAlpha(float(level));
        const auto got = probeDirections(
            "prefilter_probe", "textureLod(tSky, dir, " + std::to_string(level) + ".0).rgb",
            gpu::kTexSky, sky.cube.get(), dirs);
        double worst = 0.0, mean = 0.0;
        for (std::size_t i = 0; i < dirs.size(); ++i) {
            const glm::vec3 want = bruteForceSkyOverLobe(env, glm::vec3(dirs[i]), alpha);
            for (int c = 0; c < 3; ++c) {
                const double e = std::abs(double(got[i][c]) - want[c]) / want[c];
                worst = std::max(worst, e);
                mean += e / (3.0 * dirs.size());
            }
        }
        const std::string l = std::to_string(level);
        RecordProperty("worst_rel_error_level_" + l, std::to_string(worst));
        RecordProperty("mean_rel_error_level_" + l, std::to_string(mean));
        EXPECT_LT(worst, 0.12) << "level " << level;
        EXPECT_LT(mean, 0.03) << "level " << level;
    }
}

TEST(Render, IrradianceMapLookupOnTheGpuMatchesItsCpuTwin) {
    // The accuracy reference divides the diffuse stage by the CPU twin of this lookup, so the two
    // must agree: a sky with a sharp horizon and a bright patch, probed at directions over the
    // sphere, both poles and either side of the map's seam (-Z... +Z through u = 0 and 1).
    gl::EglContext ctx;
    auto prefilter = gl::Program::compute("sky_prefilter.comp");
    const scene::LatLong env = latLongOf(128, 64, [](glm::vec3 d) {
        return d.y > 0.0f ? glm::vec3(1.0f, 0.8f, 0.6f)
                          : glm::vec3(0.05f) + 8.0f * std::max(d.x, 0.0f);
    });
    auto sky = render::uploadSky(env, prefilter, 16);
    const scene::IrradianceMap map = scene::projectIrradianceMap(env);
    std::vector<glm::vec4> dirs = {
        {0, 1, 0, 0}, {0, -1, 0, 0}, {0.001f, 0, 1, 0}, {-0.001f, 0, 1, 0}};
    for (const auto& d : sphereDirections(60)) dirs.push_back(d);
    for (auto& d : dirs) d = glm::vec4(glm::normalize(glm::vec3(d)), 0);
    const auto got = probeDirections("irradiance_probe", "skyIrradiance(tIrradiance, dir)",
                                     gpu::kTexIrradiance, sky.irradiance.get(), dirs);
    for (std::size_t i = 0; i < dirs.size(); ++i) {
        glm::vec3 want = map(glm::vec3(dirs[i]));
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(got[i][c], want[c], 2e-3f * want[c] + 1e-5f) << "direction " << i;
    }
}

TEST(Render, TheBackgroundIsTheLatLongSkyReadAsThePathTracerReadsIt) {
    // The composite draws the sky behind geometry from the lat-long map itself (a cube resampled
    // from it filtered it twice: SSIM 0.944 of the truth's background at 1280x720, 0.994 now).
    // Every texel different, so any offset in u, v or the filter shows; probed over the sphere,
    // at both poles and either side of the seam.
    gl::EglContext ctx;
    scene::LatLong env = scene::constantLatLong(glm::vec3(0), 64, 32);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> uni(0.0f, 4.0f);
    for (auto& t : env.texels) t = glm::vec3(uni(rng), uni(rng), uni(rng));
    auto prefilter = gl::Program::compute("sky_prefilter.comp");
    auto sky = render::uploadSky(env, prefilter, 16);
    std::vector<glm::vec4> dirs = {{0, 1, 0, 0},         {0, -1, 0, 0},
                                   {0.001f, 0.2f, 1, 0}, {-0.001f, 0.2f, 1, 0},
                                   {0.01f, -0.5f, 1, 0}, {-0.01f, -0.5f, 1, 0}};
    for (const auto& d : sphereDirections(200)) dirs.push_back(d);
    for (auto& d : dirs) d = glm::vec4(glm::normalize(glm::vec3(d)), 0);
    const auto got = probeDirections(
        "background_probe", "textureLod(tSkyBackground, latLongUv(normalize(dir)), 0.0).rgb",
        gpu::kTexSkyBackground, sky.background.get(), dirs);
    for (std::size_t i = 0; i < dirs.size(); ++i) {
        const glm::vec3 want = env.sample(glm::vec3(dirs[i]));
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(got[i][c], want[c], 4e-3f * want[c] + 0.01f) << "direction " << i;
    }
}

TEST(Stability, NoNanOrInfInAnyStageOverTheGuardSweep) {
    auto dir = test::tempDir("stability");
    std::filesystem::create_directories(dir / "skies");
    // A hostile sky: fp16-limit values, negative and non-finite texels.
    const int w = 64, h = 32;
    std::vector<float> px(w * h * 4);
    for (int i = 0; i < w * h; ++i) {
        float v = (i % 7 == 0) ? 65504.0f : (i % 11 == 0) ? -100.0f : (i % 13 == 0) ? 1e20f : 0.5f;
        px[i * 4] = px[i * 4 + 1] = px[i * 4 + 2] = v;
        px[i * 4 + 3] = 1;
    }
    codec::writeFile((dir / "skies" / "hostile.exr").string(), codec::encodeExr(px, w, h));
    std::vector<test::TestMesh> meshes;
    float x = -1.5f;
    for (float rough : {0.0f, 0.001f, 0.045f, 0.3f, 1.0f}) {
        auto s = test::uvSphere({x, 0.35f, 0}, 0.3f, 32, 16);
        s.roughness = rough;
        meshes.push_back(s);
        x += 0.75f;
    }
    meshes.push_back(test::quad(1, 0.0f, {-4, -4}, {4, 4}));
    auto r = makeRenderer(dir, meshes);
    struct Case {
        glm::vec3 eye, light;
        float exposure;
    };
    const Case cases[] = {
        {{0, 1.5f, 4}, {0.3f, -1, -0.2f}, 1.0f},
        {{0, 0.02f, 5}, {0, -0.01f, -1}, 1.0f},  // grazing view and grazing light
        {{0, 6, 0.01f}, {0, -1, 0}, 1000.0f},    // straight down, huge exposure
        {{3, 0.4f, 0}, {1, -0.2f, 0}, 1e-3f},
    };
    for (const auto& c : cases) {
        auto d = test::cameraDesc(c.eye, {0, 0.3f, 0}, 64, 40);
        d.sky = "hostile";
        d.light.direction = {c.light.x, c.light.y, c.light.z};
        d.light.intensity = 1000.0f;
        d.exposure = c.exposure;
        d.pointLights.intensity = 1000.0f;
        d.stages = allStages();
        expectAllFinite(r.render(d), "case eye.y=" + std::to_string(c.eye.y));
        d.quality.computePasses = false;
        expectAllFinite(r.render(d), "fragment variant");
    }
}

TEST(Stability, BadFrameInputIsReportedNotThrown) {
    auto dir = test::tempDir("badinput");
    auto r = makeRenderer(dir, {test::quad(1, 0.0f, {-1, -1}, {1, 1})});
    auto d = test::cameraDesc({0, 1, 2}, {0, 0, 0}, 32, 32);
    d.sky = "no-such-sky";
    auto f = r.render(d);
    EXPECT_FALSE(f.ok());
    EXPECT_NE(f.error.find("no-such-sky"), std::string::npos);
    d = test::cameraDesc({0, 1, 2}, {0, 1, 2}, 32, 32);  // eye == target
    EXPECT_FALSE(r.render(d).ok());
    d = test::cameraDesc({0, 1, 2}, {0, 0, 0}, 32, 32);
    d.width = 100000;
    EXPECT_FALSE(r.render(d).ok());
    d = test::cameraDesc({0, 1, 2}, {0, 0, 0}, 32, 32);
    d.scene = "missing";
    EXPECT_FALSE(r.render(d).ok());
    // And the renderer still works afterwards.
    d = test::cameraDesc({0, 1, 2}, {0, 0, 0}, 32, 32);
    EXPECT_TRUE(r.render(d).ok());
}
