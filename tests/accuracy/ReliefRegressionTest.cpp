// The renderer's relief mapping against the truth it approximates: a tiled plane (blocks of a
// height map with grooves between them, 0.08 world units deep at the default parallax scale)
// traced as displaced geometry (accuracy/Relief.h), seen head-on and at a grazing view. The
// renderer's error is reported for both, with its two known failures measured apart: it casts no
// shadow of the relief on itself, and at grazing views the relief's profile (the notches where
// the grooves meet the plane's far edge) is not drawn.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "accuracy/Evaluation.h"
#include "accuracy/ImageFiles.h"
#include "accuracy/Metrics.h"
#include "accuracy/PathTracer.h"
#include "accuracy/Relief.h"
#include "core/Paths.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/GltfWriter.h"
#include "tests/accuracy/HeightPlane.h"

namespace bodhi::accuracy {
namespace {

constexpr float kDepthUv = core::Quality{}.parallaxScale;
constexpr float kLitNdotL = 0.1f;  // sun-facing, as the shadow score counts it

// 4 x 4 world units at y = 0, uv 0..1 tiled twice (L = 2 world units a uv unit); a 64-texel
// height map of 12 x 12-texel blocks (h = 1) and 4-texel grooves (h = 0), light blocks and dark
// grooves in the albedo, and the normal map of the displaced surface (central differences of the
// height, at the slope the displacement gives them), so what the frame misses is relief
// mapping's own error, not a normal map's.
scene::Scene tiledPlane() {
    scene::Scene s = test::uvPlane(2.0f);
    const int n = 64;
    scene::Image height{n, n, {}, false}, albedo{n, n, {}, true}, normal{n, n, {}, false};
    auto block = [&](int i, int j) {
        i = (i + n) % n, j = (j + n) % n;
        return i % 16 < 12 && j % 16 < 12;
    };
    // World units of depth per unit of height over the two texels a central difference spans.
    const float slope = kDepthUv * 2.0f / (2.0f * (2.0f / (2.0f * n)));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const std::uint8_t h = block(i, j) ? 255 : 0;
            height.rgba8.insert(height.rgba8.end(), {h, h, h, 255});
            if (block(i, j))
                albedo.rgba8.insert(albedo.rgba8.end(), {200, 190, 170, 255});
            else
                albedo.rgba8.insert(albedo.rgba8.end(), {70, 64, 58, 255});
            const glm::vec3 nt =
                glm::normalize(glm::vec3(-slope * float(block(i + 1, j) - block(i - 1, j)),
                                         -slope * float(block(i, j + 1) - block(i, j - 1)), 1.0f));
            for (int c = 0; c < 3; ++c)
                normal.rgba8.push_back(std::uint8_t(std::lround((nt[c] * 0.5f + 0.5f) * 255.0f)));
            normal.rgba8.push_back(255);
        }
    s.images = {albedo, height, normal};
    scene::Material m;
    m.name = "tiles";
    m.baseColor = {1, 1, 1, 1};
    m.roughness = 0.6f;
    m.albedoImage = 0;
    m.heightImage = 1;
    m.normalImage = 2;
    m.uvScale = 2.0f;
    s.materials.push_back(m);
    s.meshes.push_back({0, 6, 0, {}});
    return s;
}

struct ViewErrors {
    double psnr = 0, ssim = 0, mae = 0;  // the frame against the truth (MAE over the ground)
    double psnrNoRelief = 0;             // the same view rendered with relief mapping off
    double selfShadowed = 0;      // share of the ground in a shadow the relief casts on itself
    double selfShadowMissed = 0;  // of those pixels, the share the renderer draws in the sun
    int profileMissed = 0;      // pixels the truth sees the sky through and the frame draws ground
    int profileMissedFlat = 0;  // the same count against the undisplaced plane (rasterisation)
};

TEST(ReliefAgainstDisplacement, TheRenderersErrorHeadOnAndAtAGrazingViewWithItsKnownFailures) {
    const auto dir = std::filesystem::temp_directory_path() / "bodhi-relief-test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "tiles.glb").string();
    scene::saveGltf(tiledPlane(), path);
    render::RendererOptions opts;
    opts.log = false;
    opts.scenePath = path;
    render::Renderer renderer(opts);
    const std::string assets = render::resolveAssetDir("", core::dataDir());
    const scene::Scene cpu = scene::loadGltf(path);
    const scene::LatLong sky = scene::loadLatLongExr(skyPath(assets, "default"));
    const auto sh = scene::projectIrradianceSH(sky);
    const RayScene flatRays(cpu);
    const PathTracer tracer(cpu, flatRays, sky);

    core::FrameDesc desc;
    desc.width = 160;
    desc.height = 90;
    desc.pointLights.count = 0;
    desc.light.direction = {-0.55f, -0.77f, -0.32f};  // the sun about 50 degrees up
    desc.stages = {core::Stage::Depth, core::Stage::Normals, core::Stage::Shadow,
                   core::Stage::Final};
    desc.format = core::ImageFormat::Exr;
    const ReliefScene relief = displaceHeightFields(cpu, desc.quality.parallaxScale);
    const RayScene reliefRays(relief.scene);

    auto measure = [&](core::Camera cam, const char* label) {
        desc.camera = cam;
        const auto setup = render::makeFrameSetup(desc, cpu.bounds, scene::focusBounds(cpu), sh,
                                                  float(desc.quality.shadowMapSize));
        const core::FrameImage frame = renderer.render(desc);
        EXPECT_TRUE(frame.ok()) << frame.error;
        core::FrameDesc off = desc;
        off.quality.parallax = false;
        const core::FrameImage flatFrame = renderer.render(off);
        const PathImage traced =
            tracer.render(setup, {.samplesPerPixel = 32, .bounces = 1, .progress = false});
        EXPECT_EQ(traced.relief.meshes, 1u);
        const Image truth = displayImage(traced.radiance, desc.exposure);
        const Image image = finalRgb(frame);
        const Image depth = stageImage(frame, core::Stage::Depth, 1);
        const Image shadow = stageImage(frame, core::Stage::Shadow, 1);
        const Image normals = stageImage(frame, core::Stage::Normals, 3);
        const glm::vec3 sun(setup.uniforms.sunDir);
        ViewErrors e;
        Mask ground(truth.pixels(), 0);
        int groundPixels = 0, shadowed = 0, missed = 0;
        for (int y = 0; y < desc.height; ++y)
            for (int x = 0; x < desc.width; ++x) {
                const std::size_t i = std::size_t(y) * desc.width + x;
                // The pixel centre's ray, as the tracer builds it (rows top to bottom).
                const glm::vec2 ndc((x + 0.5f) / desc.width * 2.0f - 1.0f,
                                    (desc.height - 1 - y + 0.5f) / desc.height * 2.0f - 1.0f);
                const glm::vec4 a = setup.uniforms.invViewProj * glm::vec4(ndc, -1, 1);
                const glm::vec4 b = setup.uniforms.invViewProj * glm::vec4(ndc, 1, 1);
                const glm::vec3 o = glm::vec3(a) / a.w;
                const glm::vec3 d = glm::normalize(glm::vec3(b) / b.w - o);
                const bool drawn = depth.data[i] < 1.0f;
                RayScene::Hit th;
                const bool hit = reliefRays.intersect(o, d, 1e3f, th);
                e.profileMissed += !hit && drawn;
                e.profileMissedFlat += !std::isfinite(flatRays.hitDistance(o, d, 1e3f)) && drawn;
                if (!hit || !drawn) continue;
                ground[i] = 1;
                ++groundPixels;
                // A shadow the relief casts: the displaced surface faces the sun and the relief
                // hides it (a wall facing away is dark by its normal in both images).
                const std::uint32_t* idx = &relief.scene.indices[std::size_t(th.triangle) * 3];
                const glm::vec3 tn = relief.scene.vertices[idx[0]].normal * (1 - th.u - th.v) +
                                     relief.scene.vertices[idx[1]].normal * th.u +
                                     relief.scene.vertices[idx[2]].normal * th.v;
                if (glm::dot(glm::normalize(tn), sun) <= kLitNdotL) continue;
                const glm::vec3 p = o + d * th.t + glm::vec3(0, 1e-4f, 0);
                if (!reliefRays.occluded(p, sun, 1e3f)) continue;
                ++shadowed;
                // Drawn in the sun: the shadow stage lit and the shading normal facing it.
                const glm::vec3 fn(normals.data[i * 3], normals.data[i * 3 + 1],
                                   normals.data[i * 3 + 2]);
                missed += shadow.data[i] > 0.5f && glm::dot(fn, sun) > kLitNdotL;
            }
        // For looking at: the truth and the frame side by side, in the test's folder.
        writePng((dir / (std::string(label) + "_truth.png")).string(), truth);
        writePng((dir / (std::string(label) + "_frame.png")).string(), image);
        e.psnr = psnr(truth, image);
        e.ssim = ssim(truth, image);
        e.mae = mae(truth, image, ground);
        e.psnrNoRelief = psnr(truth, finalRgb(flatFrame));
        e.selfShadowed = groundPixels ? double(shadowed) / groundPixels : 0.0;
        e.selfShadowMissed = shadowed ? double(missed) / shadowed : 0.0;
        return e;
    };
    core::Camera headOn;
    headOn.eye = {0.0f, 2.5f, 0.0f};
    headOn.target = {0.0f, 0.0f, 0.0f};
    headOn.up = {0.0f, 0.0f, -1.0f};
    core::Camera grazing;
    grazing.eye = {0.0f, 0.35f, 2.6f};  // about 6 degrees over the ground at the target
    grazing.target = {0.0f, 0.0f, -0.5f};
    grazing.fovDeg = 30.0f;
    const ViewErrors h = measure(headOn, "head_on"), g = measure(grazing, "grazing");
    for (const auto& [name, e] : {std::pair{"head_on", h}, std::pair{"grazing", g}}) {
        const std::string n = name;
        RecordProperty(n + "_psnr", std::to_string(e.psnr));
        RecordProperty(n + "_ssim", std::to_string(e.ssim));
        RecordProperty(n + "_ground_mae", std::to_string(e.mae));
        RecordProperty(n + "_psnr_relief_off", std::to_string(e.psnrNoRelief));
        RecordProperty(n + "_self_shadowed", std::to_string(e.selfShadowed));
        RecordProperty(n + "_self_shadow_missed", std::to_string(e.selfShadowMissed));
        RecordProperty(n + "_profile_missed", std::to_string(e.profileMissed));
        RecordProperty(n + "_profile_missed_flat", std::to_string(e.profileMissedFlat));
        std::printf(
            "%s: PSNR %.2f dB, SSIM %.4f, ground MAE %.4f; relief off %.2f dB; self-shadowed "
            "%.1f%% of the ground, %.1f%% of it drawn lit; sky seen through the relief but drawn "
            "%d px (flat plane: %d)\n",
            name, e.psnr, e.ssim, e.mae, e.psnrNoRelief, 100 * e.selfShadowed,
            100 * e.selfShadowMissed, e.profileMissed, e.profileMissedFlat);
    }
    // Measured here (llvmpipe, 160x90, 32-spp truth): head-on 22.97 dB / SSIM 0.932, grazing
    // 20.87 dB / 0.847; relief off 17.97 / 15.78 dB.
    // Relief mapping brings the frame closer to the displaced truth at both views (against a
    // flat truth it would take it away), and the grazing view is the worse.
    EXPECT_GT(h.psnr, h.psnrNoRelief + 2.0);
    EXPECT_GT(g.psnr, g.psnrNoRelief + 2.0);
    EXPECT_GT(h.psnr, 21.0);
    EXPECT_GT(h.ssim, 0.90);
    EXPECT_GT(g.psnr, 19.0);
    EXPECT_GT(g.ssim, 0.80);
    EXPECT_LT(g.ssim, h.ssim - 0.03);
    // The known failures, measured: the truth's relief shadows itself (7.4 % of the ground
    // head-on, 2.3 % grazing) where the frame draws about half (head-on) to three quarters
    // (grazing) of it in the sun; at the grazing view the sky shows through the grooves at the
    // far edge where the frame draws ground (56 pixels; none against the flat plane, none
    // head-on). Should the renderer learn either, these fail and docs/accuracy.md is to change.
    EXPECT_GT(h.selfShadowed, 0.04);
    EXPECT_GT(h.selfShadowMissed, 0.3);
    EXPECT_GT(g.selfShadowMissed, 0.3);
    EXPECT_GT(g.profileMissed, 20);
    EXPECT_EQ(g.profileMissedFlat, 0);
    EXPECT_EQ(h.profileMissed, 0);
}

}  // namespace
}  // namespace bodhi::accuracy
