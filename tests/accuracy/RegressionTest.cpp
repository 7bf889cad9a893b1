// Regression guard: at default quality each term's error on the default scene stays under the
// thresholds of docs/accuracy.md. Small frame and few AO rays so it runs in seconds on llvmpipe;
// the thresholds leave room over what this frame measures (see the doc) for driver variation,
// and fail when a stage regresses by a visible amount.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include <fstream>

#include <nlohmann/json.hpp>

#include "accuracy/Commands.h"
#include "accuracy/Evaluation.h"
#include "accuracy/Metrics.h"
#include "accuracy/PathTracer.h"
#include "accuracy/Sweep.h"
#include "core/Paths.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/GltfWriter.h"

namespace bodhi::accuracy {
namespace {

render::RendererOptions quiet() {
    render::RendererOptions opts;
    opts.log = false;
    return opts;
}

SceneCase defaultScene(int width, int height) {
    SceneCase sc;
    sc.name = "default";
    sc.desc.width = width;
    sc.desc.height = height;
    return sc;
}

TEST(AccuracyRegression, DefaultSceneErrorsStayUnderThresholds) {
    render::Renderer renderer(quiet());
    const SceneCase sc = defaultScene(160, 90);
    ReferenceOptions ro;
    ro.aoRays = 1024;  // its noise (0.003) must stay under a quarter of GTAO's error here
    ro.skyRays = 1024;
    ro.progress = false;
    Evaluator ev(renderer, sc, render::resolveAssetDir("", core::dataDir()), ro);
    TermErrors e = ev.score(ev.render(sc.desc), sc.desc.quality);
    RecordProperty("shadow_mae", std::to_string(e.shadowMae));
    RecordProperty("shadow_over_shadowed", std::to_string(e.shadowOverShadowed));
    RecordProperty("shadow_over_penumbra", std::to_string(e.shadowOverPenumbra));
    RecordProperty("ao_mae", std::to_string(e.aoMae));
    RecordProperty("sky_occlusion_mae", std::to_string(e.skyOcclusionMae));
    RecordProperty("diffuse_rel_mae", std::to_string(e.diffuseRelMae));
    RecordProperty("specular_rel_mae", std::to_string(e.specularRelMae));
    RecordProperty("reflection_rel_mae", std::to_string(e.reflectionRelMae));
    EXPECT_LT(e.shadowMae, 0.02);
    EXPECT_LT(e.shadowLitButDark, 0.01);
    EXPECT_LT(e.shadowDarkButLit, 0.02);  // light bleeding
    // Over the truly shadowed pixels and the penumbra band the rate is higher than over every
    // sun-facing pixel (most of them lit and easy), and bounded.
    EXPECT_GT(e.shadowOverShadowed, e.shadowLitButDark + e.shadowDarkButLit);
    EXPECT_LT(e.shadowOverShadowed, 0.06);
    EXPECT_LT(e.shadowOverPenumbra, 0.06);
    // Against cosine-weighted visibility within the scene-scaled radius (SSAO is not in the
    // default frame; scored all the same).
    EXPECT_LT(e.aoMae, 0.08);  // 0.061 here
    // Sky occlusion against traced visibility, and the diffuse it lights.
    EXPECT_LT(e.skyOcclusionMae, 0.05);  // 0.039 here
    EXPECT_LT(e.diffuseRelMae, 0.065);   // 5.0 % here (the map alone against brute force: 0.07 %)
    EXPECT_GT(e.finalPsnr, 38.0);
    EXPECT_GT(e.finalSsim, 0.99);
    // The reference's own noise must stay well below what it measures.
    EXPECT_LT(ev.reference().aoStdErrMean, 0.25 * e.aoMae);
    EXPECT_LT(ev.reference().skyVisibilityStdErrMean, 0.25 * e.skyOcclusionMae);
    EXPECT_LT(ev.reflectionTruthNoise(), 0.25 * e.reflectionRelMae);
    // The sun's lobe and the sky's against the glTF BRDF's (0.37 and 0.36 per pixel here, 1.22x
    // and 0.87x on average: relief and the split sum's round lobe); a black stage would score
    // 1.0, a lobe of another model (Beckmann) or an unfiltered sky about 0.9.
    RecordProperty("specular_mean_ratio", std::to_string(e.specularMeanRatio));
    RecordProperty("reflection_mean_ratio", std::to_string(e.reflectionMeanRatio));
    EXPECT_LT(e.specularRelMae, 0.5);
    EXPECT_LT(e.reflectionRelMae, 0.5);
    EXPECT_GT(e.specularMeanRatio, 0.75);
    EXPECT_LT(e.specularMeanRatio, 1.4);
    EXPECT_GT(e.reflectionMeanRatio, 0.75);
    EXPECT_LT(e.reflectionMeanRatio, 1.25);
    // The unoccluded irradiance table (kept for comparing irradiance methods, mean ~5e-5, max
    // ~3e-3 here).
    EXPECT_LT(ev.reference().irradianceMeanRelError, 0.001);
    EXPECT_LT(ev.reference().irradianceMaxRelError, 0.01);
    // Both shadow filters meet the shadow bound of docs/accuracy.md, at most 0.5 % of the
    // sun-facing pixels misclassified against the ray-traced visibility (in this test, not one of
    // its own: ctest runs each test in its own process, and the reference is the expensive part).
    for (auto filter : {core::ShadowFilter::Vsm, core::ShadowFilter::Evsm}) {
        core::FrameDesc d = sc.desc;
        d.quality.shadowFilter = filter;
        const TermErrors s = ev.score(ev.render(d), d.quality);
        const std::string name = filter == core::ShadowFilter::Vsm ? "vsm" : "evsm";
        RecordProperty(name + "_shadow_mae", std::to_string(s.shadowMae));
        EXPECT_LT(s.shadowMae, 0.005) << name;
        EXPECT_LE(s.shadowLitButDark + s.shadowDarkButLit, 0.005) << name;
    }
    // Scored against the top-quality frame (rendered once a pixel) a supersampled frame can only
    // look worse, so the sweep leaves supersample out here.
    // The GPU cost renders unmeasured for costWarmupMs first, so the clocks a scoring pause let
    // fall are up again: the call lasts at least that long.
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_GT(ev.servedGpuMs(sc.desc, 1, 300), 0.0);
    const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - t0;
    EXPECT_GE(took.count(), 300.0);
    SweepOptions so;
    so.repeats = 1;
    so.costWarmupMs = 0;  // llvmpipe's clock does not fall while the CPU scores
    so.progress = false;
    so.knobs = {"supersample", "jpeg_quality"};
    const auto rows = runSweep(ev, so);
    EXPECT_EQ(rows.size(), 6u);  // the starting row and the JPEG qualities, no supersample
    // A row's GPU cost is Evaluator::servedGpuMs: the JPEG rows' too, with the GPU encoder in it
    // and no TurboJPEG wall time added (the CPU cost adds that).
    for (const auto& r : rows) {
        EXPECT_GT(r.costMs, 0.0) << r.knob << " " << r.value;
        EXPECT_EQ(r.costMs, r.gpuMs) << r.knob << " " << r.value;
    }
    // Sky occlusion brings the final image closer to the path-traced direct-lighting truth (the
    // dragon's coils lose the sky they cannot see): measured 18.56 -> 18.97 dB here at 32 spp
    // against the truth with the ground's height field displaced.
    PathTracer tracer(ev.cpuScene(), ev.rays(), ev.sky());
    PathOptions po;
    po.samplesPerPixel = 32;
    po.bounces = 1;
    po.progress = false;
    const Image truth = displayImage(tracer.render(ev.setup(), po).radiance, sc.desc.exposure);
    core::FrameDesc off = sc.desc;
    off.quality.skyOcclusion = false;
    const Image withOcclusion = finalRgb(ev.render(sc.desc)), without = finalRgb(ev.render(off));
    const double psnrOn = psnr(truth, withOcclusion), psnrOff = psnr(truth, without);
    RecordProperty("final_psnr_vs_path_traced_sky_occlusion_on", std::to_string(psnrOn));
    RecordProperty("final_psnr_vs_path_traced_sky_occlusion_off", std::to_string(psnrOff));
    EXPECT_GT(psnrOn, psnrOff + 0.3);
    EXPECT_GT(ssim(truth, withOcclusion), ssim(truth, without));
}

TEST(AccuracyRegression, TheReferenceRunWritesTheSpecularAndReflectionErrors) {
    ReferenceRun run;
    run.scene = defaultScene(96, 54);
    const auto dir = std::filesystem::temp_directory_path() / "bodhi-reference-terms-test";
    std::filesystem::create_directories(dir);
    run.output = (dir / "default").string();
    run.reference.aoRays = 16;
    run.reference.skyRays = 64;
    run.reference.progress = false;
    run.path.samplesPerPixel = 0;
    ASSERT_EQ(runReference(run), 0);
    std::ifstream in(run.output + "_errors.json");
    ASSERT_TRUE(in.good());
    const nlohmann::json j = nlohmann::json::parse(in);
    const auto& e = j.at("errors");
    for (const char* key : {"specular_rel_mae", "reflection_rel_mae", "point_lights_rel_mae"}) {
        ASSERT_TRUE(e.contains(key) && e.at(key).is_number()) << key;
        const double v = e.at(key).get<double>();
        RecordProperty(key, std::to_string(v));
        // Finite and plausible: above the truth's noise, below "nothing alike" (2 would be a
        // frame twice the truth everywhere).
        EXPECT_GT(v, 0.05) << key;
        EXPECT_LT(v, 1.5) << key;
    }
    for (const char* key :
         {"specular_mean_ratio", "reflection_mean_ratio", "point_lights_mean_ratio"}) {
        ASSERT_TRUE(e.contains(key) && e.at(key).is_number()) << key;
        EXPECT_GT(e.at(key).get<double>(), 0.2) << key;
        EXPECT_LT(e.at(key).get<double>(), 5.0) << key;
    }
    // The figures are over the pixels that see the scene: most of the frame, not the sky's.
    const auto pixels = j.at("term_truth_pixels").get<std::size_t>();
    EXPECT_GT(pixels, 96u * 54u / 2);
    EXPECT_LT(pixels, 96u * 54u);
    const double noise = j.at("reflection_truth_noise").get<double>();
    EXPECT_GT(noise, 0.0);
    EXPECT_LT(noise, e.at("reflection_rel_mae").get<double>());
    for (const char* file : {"_specular.exr", "_reflection.exr"})
        EXPECT_TRUE(std::filesystem::exists(run.output + file)) << file;
    std::filesystem::remove_all(dir);
}

TEST(AccuracyRegression, ASupersampledFramesTruthsAreTracedAtTheAskedSizeThroughPixelCentres) {
    render::Renderer renderer(quiet());
    SceneCase one = defaultScene(64, 36);
    SceneCase two = one;
    two.desc.quality.supersample = 2;
    ReferenceOptions ro;
    ro.aoRays = 1;
    ro.progress = false;
    ro.finalTruthSpp = 4;
    // Before: the supersampled setup's 128x72 viewport traced a 128x72 final truth ("images
    // differ in size" when scored), and the shadow truth came from box-filtered depths.
    const Evaluator a(renderer, one, render::resolveAssetDir("", core::dataDir()), ro);
    const Evaluator b(renderer, two, render::resolveAssetDir("", core::dataDir()), ro);
    EXPECT_EQ(b.referenceFinal().width, 64);
    EXPECT_EQ(b.referenceFinal().height, 36);
    EXPECT_EQ(mae(a.reference().shadow, b.reference().shadow), 0.0);
    EXPECT_EQ(psnr(a.referenceFinal(), b.referenceFinal()),
              std::numeric_limits<double>::infinity());
    // The supersampled frame itself is scored against them.
    const TermErrors e = b.score(b.render(two.desc), two.desc.quality);
    EXPECT_TRUE(std::isfinite(e.finalSsim));
}

// At supersample k the shadow and AO stages come back box-filtered over k x k samples; scored
// against truths traced through pixel centres they looked worse than at 1x (320x180: shadow MAE
// 0.0080 at k = 2 against 0.0022). They are scored against truths over the same sub-pixel
// positions, box-filtered the same way.
TEST(AccuracyRegression, ASupersampledFramesShadowAndAoAreScoredOverThePixelsArea) {
    render::Renderer renderer(quiet());
    const SceneCase sc = defaultScene(128, 72);
    ReferenceOptions ro;
    ro.aoRays = 16;
    ro.progress = false;
    const Evaluator ev(renderer, sc, render::resolveAssetDir("", core::dataDir()), ro);
    core::FrameDesc ss = sc.desc;
    ss.quality.supersample = 2;
    const core::FrameImage frame = ev.render(ss);
    const TermErrors one = ev.score(ev.render(sc.desc), sc.desc.quality);
    const TermErrors two = ev.score(frame, ss.quality);
    EXPECT_EQ(&ev.shadowTruth(sc.desc.quality), &ev.reference().shadow);
    // The area truth is fractional along shadow edges; the pixel-centre one is 0 or 1.
    const Image& area = ev.shadowTruth(ss.quality);
    ASSERT_EQ(area.width, 128);
    ASSERT_EQ(area.height, 72);
    int partial = 0;
    for (float v : area.data) partial += v > 0.01f && v < 0.99f;
    EXPECT_GT(partial, 20);
    // The same frame against the pixel centres, N.L-weighted as the score is.
    const Image shadow = stageImage(frame, core::Stage::Shadow, 1);
    const glm::vec3 sun(ev.setup().uniforms.sunDir);
    double centreErr = 0, areaErr = 0, weight = 0;
    for (std::size_t p = 0; p < shadow.pixels(); ++p) {
        if (!ev.gbuffer().geometry[p]) continue;
        const double w = std::max(0.0f, glm::dot(ev.gbuffer().normal[p], sun));
        centreErr += w * std::abs(shadow.data[p] - ev.reference().shadow.data[p]);
        areaErr += w * std::abs(shadow.data[p] - area.data[p]);
        weight += w;
    }
    RecordProperty("shadow_mae_ss1", std::to_string(one.shadowMae));
    RecordProperty("shadow_mae_ss2_centres", std::to_string(centreErr / weight));
    RecordProperty("shadow_mae_ss2_area", std::to_string(two.shadowMae));
    RecordProperty("ao_mae_ss1", std::to_string(one.aoMae));
    RecordProperty("ao_mae_ss2_area", std::to_string(two.aoMae));
    EXPECT_NEAR(two.shadowMae, areaErr / weight, 1e-9);
    EXPECT_LT(two.shadowMae, 0.7 * centreErr / weight);
    EXPECT_LT(two.shadowMae, 2.0 * one.shadowMae);
    EXPECT_LT(two.aoMae, one.aoMae);
}

// `bodhi quality --truth-spp N`: the sweep's final term against the path-traced direct truth
// instead of the renderer's own top-quality frame. Only then can it credit what the top-quality
// frame does not have, such as supersampling (320x180, 32 spp: SSIM 0.846 at 1, 0.945 at 2).
TEST(AccuracyRegression, TheFinalTermCanBeScoredAgainstThePathTracedTruth) {
    render::Renderer renderer(quiet());
    const SceneCase sc = defaultScene(128, 72);
    ReferenceOptions ro;
    ro.aoRays = 1;  // the AO term is not what this checks
    ro.progress = false;
    ro.finalTruthSpp = 32;
    Evaluator ev(renderer, sc, render::resolveAssetDir("", core::dataDir()), ro);
    // The reference is the path tracer's display image (same seed, same frame setup).
    PathOptions po;
    po.samplesPerPixel = 32;
    po.bounces = 1;
    po.progress = false;
    const Image truth =
        displayImage(PathTracer(ev.cpuScene(), ev.rays(), ev.sky()).render(ev.setup(), po).radiance,
                     sc.desc.exposure);
    EXPECT_GT(psnr(truth, ev.referenceFinal()), 60.0);
    // Not the top-quality render.
    core::FrameDesc top = sc.desc;
    top.quality = topQuality(sc.desc.quality);
    EXPECT_LT(psnr(finalRgb(ev.render(top)), ev.referenceFinal()), 30.0);
    // Scored against it, supersampling is better (against the top-quality frame, rendered once a
    // pixel, it would score worse).
    core::FrameDesc ss = sc.desc;
    ss.quality.supersample = 2;
    const TermErrors one = ev.score(ev.render(sc.desc), sc.desc.quality);
    const TermErrors two = ev.score(ev.render(ss), ss.quality);
    RecordProperty("final_ssim_ss1", std::to_string(one.finalSsim));
    RecordProperty("final_ssim_ss2", std::to_string(two.finalSsim));
    EXPECT_GT(two.finalSsim, one.finalSsim + 0.02);
    EXPECT_GT(two.finalPsnr, one.finalPsnr + 1.0);
    // And by FLIP (lower is better), the third final-image score.
    RecordProperty("final_flip_ss1", std::to_string(one.finalFlip));
    RecordProperty("final_flip_ss2", std::to_string(two.finalFlip));
    ASSERT_TRUE(std::isfinite(one.finalFlip) && std::isfinite(two.finalFlip));
    EXPECT_GT(one.finalFlip, 0.0);
    EXPECT_LT(two.finalFlip, one.finalFlip);
    // A guard on the default frame's accuracy itself, not only on its convergence (the
    // top-quality render it is otherwise scored against moves with it). Measured here on
    // llvmpipe against the glTF-BRDF truth with the ground's height field displaced: SSIM 0.707,
    // PSNR 18.90 dB, FLIP 0.164 (the 32-spp truth at 128x72 is noisy, hence the low SSIM).
    RecordProperty("final_psnr_ss1", std::to_string(one.finalPsnr));
    RecordProperty("final_ssim_ss1", std::to_string(one.finalSsim));
    EXPECT_GT(one.finalSsim, 0.70);
    EXPECT_GT(one.finalPsnr, 18.5);
    EXPECT_LT(one.finalFlip, 0.17);
    // So the sweep moves supersample only then (against the top-quality frame it is left out:
    // checked in DefaultSceneErrorsStayUnderThresholds).
    SweepOptions so;
    so.repeats = 1;
    so.costWarmupMs = 0;
    so.progress = false;
    so.knobs = {"supersample", "temporal"};
    so.temporalFrames = 4;
    const auto rows = runSweep(ev, so);
    ASSERT_EQ(rows.size(), 1 + knobValues("supersample").size() + knobValues("temporal").size());
    int temporalRows = 0;
    for (const auto& r : rows) {
        EXPECT_TRUE(std::isfinite(r.errors.finalSsim)) << r.knob << " " << r.value;
        // A temporal row's jittered G-buffer stages are not scored against truths traced through
        // the pixel centres: only its final is (empty cells, not inflated errors).
        const bool temporal = r.quality.temporal == core::Temporal::Taa;
        temporalRows += temporal;
        EXPECT_EQ(std::isnan(r.errors.shadowMae), temporal) << r.knob << " " << r.value;
        EXPECT_EQ(std::isnan(r.errors.skyOcclusionMae), temporal) << r.knob << " " << r.value;
    }
    EXPECT_EQ(temporalRows, 1);
}

// GTAO's error must not grow with the frame: the same check of the AO alone at twice the size
// (the full evaluator's sky table would cost another 20-40 s here; the AO truth takes ~1 s).
// The truth is cosine-weighted visibility within the renderer's scene-scaled radius.
TEST(AccuracyRegression, GtaoErrorAtTwiceTheSizeStaysBounded) {
    render::Renderer renderer(quiet());
    const std::string assets = render::resolveAssetDir("", core::dataDir());
    core::FrameDesc desc;
    desc.width = 320;
    desc.height = 180;
    desc.stages = evaluationStages();
    desc.format = core::ImageFormat::Exr;
    const scene::Scene cpu = scene::loadGltf(defaultScenePath(assets));
    const auto sh = scene::projectIrradianceSH(scene::loadLatLongExr(skyPath(assets, desc.sky)));
    const auto setup = render::makeFrameSetup(desc, cpu.bounds, scene::focusBounds(cpu), sh,
                                              float(desc.quality.shadowMapSize));
    const core::FrameImage frame = renderer.render(desc);
    ASSERT_TRUE(frame.ok()) << frame.error;
    const GBuffer gb = gbufferFromFrame(frame, setup.uniforms.invViewProj);
    RayScene rays(cpu, 2);
    ReferenceOptions ro;
    ro.aoRays = 256;  // mean standard error 0.009: under the bound's margin
    ro.aoRadius = setup.uniforms.ssaoRadius;
    ro.progress = false;
    const Image truth = traceAo(rays, gb, ro);
    const double aoMae = mae(truth, stageImage(frame, core::Stage::Ssao, 1), gb.geometry);
    RecordProperty("ao_mae_320x180", std::to_string(aoMae));
    // GTAO against ray visibility without its own falloff: about 0.06 at this size, above the
    // 0.05 AO target (docs/accuracy.md), in a stage the default frame does not show.
    EXPECT_LT(aoMae, 0.075);
}

// A ground of 8 x 8 at y = 0 in material `m`, its vertex normals up, wound counter-clockwise
// seen from above or (`wronglyWound`) against its normals.
scene::Scene groundScene(const scene::Material& m, bool wronglyWound) {
    scene::Scene s;
    s.materials.push_back(m);
    for (glm::vec3 p : {glm::vec3(-4, 0, -4), {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) {
        scene::Vertex v{};
        v.position = p;
        v.normal = {0, 1, 0};
        s.vertices.push_back(v);
        s.bounds.add(p);
    }
    s.indices = wronglyWound ? std::vector<std::uint32_t>{0, 2, 1, 0, 3, 2}
                             : std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3};
    s.meshes.push_back({0, 6, 0, {}});
    return s;
}

// A ground wound against its vertex normals (as 1,898 of the dragon's triangles are) with a box
// on it: the truth shades it by its normals, not black, and the renderer's error against that
// truth is what it is for the same ground wound the right way.
TEST(AccuracyRegression, AWronglyWoundGroundIsTracedAndScoredLikeARightlyWoundOne) {
    const auto dir = std::filesystem::temp_directory_path() / "bodhi-winding-test";
    std::filesystem::create_directories(dir);
    Image truths[2];
    TermErrors errors[2];
    for (int wrong = 0; wrong < 2; ++wrong) {
        scene::Material m;
        m.name = "ground";
        m.baseColor = {0.7f, 0.7f, 0.7f, 1.0f};
        m.roughness = 0.6f;
        scene::Scene s = groundScene(m, wrong);
        scene::Material boxMat = m;
        boxMat.name = "box";
        const float h = 0.5f;
        std::vector<glm::vec3> pos;
        std::vector<std::uint32_t> idx;
        auto quad = [&](glm::vec3 o, glm::vec3 du, glm::vec3 dv) {
            const auto b = std::uint32_t(pos.size());
            pos.insert(pos.end(), {o, o + du, o + du + dv, o + dv});
            idx.insert(idx.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
        };
        const glm::vec3 lo(-h, 0, -h), x(2 * h, 0, 0), y(0, 2 * h, 0), z(0, 0, 2 * h);
        quad(lo, z, y), quad(lo + x, y, z), quad(lo + y, z, x), quad(lo, y, x), quad(lo + z, x, y);
        scene::addMesh(s, "box", pos, idx, boxMat);
        const std::string path = (dir / (wrong ? "wrong.glb" : "right.glb")).string();
        scene::saveGltf(s, path);
        render::RendererOptions opts = quiet();
        opts.scenePath = path;
        render::Renderer renderer(opts);
        SceneCase sc = defaultScene(96, 54);
        sc.name = "winding";
        sc.scenePath = path;
        ReferenceOptions ro;
        ro.aoRays = 16;
        ro.skyRays = 64;
        ro.finalTruthSpp = 16;
        ro.progress = false;
        const Evaluator ev(renderer, sc, render::resolveAssetDir("", core::dataDir()), ro);
        truths[wrong] = ev.referenceFinal();
        errors[wrong] = ev.score(ev.render(sc.desc), sc.desc.quality);
        RecordProperty(std::string(wrong ? "wrong" : "right") + "_final_psnr",
                       std::to_string(errors[wrong].finalPsnr));
    }
    // The two truths are the same image up to their own noise (a tracer that faced normals by
    // winding would draw the wrongly wound ground black), and so is the renderer's score.
    EXPECT_GT(psnr(truths[0], truths[1]), 30.0);
    EXPECT_NEAR(errors[1].finalPsnr, errors[0].finalPsnr, 1.0);
    EXPECT_NEAR(errors[1].diffuseRelMae, errors[0].diffuseRelMae, 0.02);
    // The specular and reflection truths face the ground by the geometry too.
    EXPECT_NEAR(errors[1].specularRelMae, errors[0].specularRelMae, 0.02);
    EXPECT_NEAR(errors[1].specularMeanRatio, errors[0].specularMeanRatio, 0.02);
    EXPECT_NEAR(errors[1].reflectionMeanRatio, errors[0].reflectionMeanRatio, 0.05);
}

// The path tracer refuses alpha cut-outs by name; the Evaluator keeps the truths that do not
// need it and leaves the specular, reflection and point-light figures not applicable.
TEST(AccuracyRegression, ASceneThePathTracerRefusesIsScoredWithoutItsTerms) {
    const auto dir = std::filesystem::temp_directory_path() / "bodhi-refused-test";
    std::filesystem::create_directories(dir);
    scene::Material m;
    m.name = "cut-out ground";
    m.alphaMode = scene::AlphaMode::Mask;
    const scene::Scene s = groundScene(m, false);
    const std::string path = (dir / "cutout.glb").string();
    scene::saveGltf(s, path);
    render::RendererOptions opts = quiet();
    opts.scenePath = path;
    render::Renderer renderer(opts);
    SceneCase sc = defaultScene(64, 36);
    sc.scenePath = path;
    ReferenceOptions ro;
    ro.aoRays = 16;
    ro.skyRays = 16;
    ro.progress = false;
    const Evaluator ev(renderer, sc, render::resolveAssetDir("", core::dataDir()), ro);
    const TermErrors e = ev.score(ev.render(sc.desc), sc.desc.quality);
    EXPECT_TRUE(std::isfinite(e.diffuseRelMae));
    EXPECT_TRUE(std::isnan(e.specularRelMae));
    EXPECT_TRUE(std::isnan(e.reflectionRelMae));
    TermErrors lights;
    ev.scorePointLights(sc.desc, lights);
    EXPECT_TRUE(std::isnan(lights.pointLightsRelMae));
    try {
        ev.tracer();
        ADD_FAILURE() << "the tracer of a refused scene";
    } catch (const std::runtime_error& refused) {
        EXPECT_NE(std::string(refused.what()).find("cut-out ground"), std::string::npos)
            << refused.what();
    }
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace bodhi::accuracy
