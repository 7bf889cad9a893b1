#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "accuracy/Commands.h"
#include "accuracy/Evaluation.h"
#include "accuracy/ImageFiles.h"
#include "accuracy/JsonOut.h"
#include "accuracy/PathTracer.h"
#include "accuracy/StressScenes.h"
#include "codec/ImageCodec.h"
#include "core/Paths.h"

namespace bodhi::accuracy {

namespace {

// The direct truth accumulated in chunks with their own seeds up to o.samplesPerPixel, scored
// against the frame at each of `at` samples a pixel on the way: the final's SSIM against the
// truth's own convergence, with the half-vs-half PSNR of the truth at each; SSIM(n) is then
// extrapolated to n -> infinity (extrapolateConverged).
PathImage convergedDirect(const PathTracer& tracer, const render::FrameSetup& setup, PathOptions o,
                          std::vector<int> at, float exposure, const Image& lossless,
                          const Image& jpeg, nlohmann::json& out) {
    std::sort(at.begin(), at.end());
    at.erase(std::unique(at.begin(), at.end()), at.end());
    std::erase_if(at, [&](int n) { return n <= 0 || n > o.samplesPerPixel; });
    if (at.empty() || at.back() != o.samplesPerPixel) at.push_back(o.samplesPerPixel);
    PathImage sum;
    int done = 0;
    std::vector<std::pair<int, double>> ssimAt;
    for (int n : at) {
        PathOptions chunk = o;
        chunk.samplesPerPixel = n - done;
        chunk.seed = o.seed + 7919u * std::uint64_t(done + 1);
        const PathImage part = tracer.render(setup, chunk);
        if (done == 0) {
            sum = part;
        } else {
            const float wa = float(done) / float(n), wb = float(n - done) / float(n);
            for (std::size_t i = 0; i < sum.radiance.data.size(); ++i) {
                sum.radiance.data[i] = wa * sum.radiance.data[i] + wb * part.radiance.data[i];
                sum.evenHalf.data[i] = wa * sum.evenHalf.data[i] + wb * part.evenHalf.data[i];
                sum.oddHalf.data[i] = wa * sum.oddHalf.data[i] + wb * part.oddHalf.data[i];
            }
            sum.seconds += part.seconds;
            sum.droppedSamples += part.droppedSamples;
        }
        done = n;
        const Image truth = displayImage(sum.radiance, exposure);
        const double half = halfPsnr(sum, exposure), sl = ssim(truth, lossless),
                     sj = ssim(truth, jpeg), pl = psnr(truth, lossless);
        ssimAt.emplace_back(n, sl);
        std::printf(
            "  convergence: %5d spp  half-vs-half %.2f dB  final lossless SSIM %.4f "
            "PSNR %.2f dB  JPEG SSIM %.4f  (%.1f s)\n",
            n, half, sl, pl, sj, sum.seconds);
        out.push_back({{"samples_per_pixel", n},
                       {"half_vs_half_psnr", half},
                       {"lossless_ssim", sl},
                       {"lossless_psnr", pl},
                       {"jpeg_ssim", sj},
                       {"seconds", sum.seconds}});
    }
    if (ssimAt.size() >= 2) {
        const ConvergedEstimate c = extrapolateConverged(ssimAt);
        std::printf("  convergence: lossless SSIM extrapolated to infinite spp %.4f (%s spp)\n",
                    c.value, c.method.c_str());
        out.push_back({{"samples_per_pixel", nullptr},
                       {"lossless_ssim_extrapolated", c.value},
                       {"extrapolation", c.method}});
    }
    return sum;
}

}  // namespace

int runReference(ReferenceRun run) {
    SceneCase& sc = run.scene;
    const std::string& output = run.output;
    const std::string& stress = run.stress;
    ReferenceOptions& ro = run.reference;
    PathOptions& po = run.path;
    // Results as they come, not all at once at exit when stdout is a pipe.
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const auto wall0 = std::chrono::steady_clock::now();
    const auto wall = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    };
    try {
        std::string assetDir = render::resolveAssetDir("", core::dataDir());
        if (!stress.empty()) {
            std::string dir = std::filesystem::temp_directory_path() / "bodhi-stress";
            std::filesystem::create_directories(dir);
            std::string path = dir + "/" + stress + ".glb";
            writeStressScene(stress, path);
            sc = stressSceneCase(stress, path, sc.desc);
        }
        ro.aoRadius = sc.desc.quality.ssaoRadius;
        render::RendererOptions opts;
        opts.scenePath = sc.scenePath;
        opts.log = false;
        render::Renderer renderer(opts);
        Evaluator ev(renderer, sc, assetDir, ro);
        const Reference& ref = ev.reference();
        if (run.temporalFrames > 0) {
            ev.runUpTemporalHistory(sc.desc, run.temporalFrames, run.orbitDegPerS);
            std::printf(
                "temporal: %d frames along an orbit of %.1f deg/s at 30 frames/s end at the "
                "view\n",
                run.temporalFrames, run.orbitDegPerS);
        }
        auto frame = ev.render(sc.desc);
        TermErrors e = ev.score(frame, sc.desc.quality);
        // The point lights need renders of their own (with and without them), so only a frame
        // without a temporal history in it is scored for them.
        if (run.temporalFrames == 0) ev.scorePointLights(sc.desc, e);
        int side = int(std::lround(std::sqrt(double(ro.aoRays))));
        std::printf(
            "reference of '%s' at %dx%d: %.1f s wall so far (ray-traced truth %.1f s of it) on "
            "%d threads\n",
            sc.name.c_str(), sc.desc.width, sc.desc.height, wall(), ref.seconds, ro.threads);
        std::printf(
            "  its own noise: shadow exact (one ray to a directional light); ao %d rays, "
            "mean standard error %.4f (worst pixel <= %.4f); sky light %d rays, visibility "
            "standard error ~%.4f\n",
            side * side, ref.aoStdErrMean, ref.aoStdErrMax, ro.skyRays,
            ref.skyVisibilityStdErrMean);
        std::printf(
            "  shadow   MAE (N.L-weighted) %.4f, lit-but-dark %.2f%%, dark-but-lit (bleeding) "
            "%.2f%%\n",
            e.shadowMae, 100 * e.shadowLitButDark, 100 * e.shadowDarkButLit);
        std::printf(
            "  shadow   misclassified over truly shadowed pixels %.2f%%, over the penumbra band "
            "(+-%d px) %.2f%%\n",
            100 * e.shadowOverShadowed, kPenumbraBandPixels, 100 * e.shadowOverPenumbra);
        std::printf("  sky occlusion MAE %.4f (against traced cosine visibility; %s)\n",
                    e.skyOcclusionMae,
                    sc.desc.quality.skyOcclusion ? "in this frame" : "off in this frame");
        std::printf(
            "  ssao     MAE %.4f, RMSE %.4f (against visibility within %.3f world units; "
            "%s)\n",
            e.aoMae, e.aoRmse, ev.aoRadiusWorld(),
            sc.desc.quality.skyOcclusion
                ? "not in this frame: the final applies SSAO only without sky occlusion"
                : "in this frame");
        std::printf("  diffuse  relative MAE %.4f (albedo x traced sky light past the scene)\n",
                    e.diffuseRelMae);
        std::printf(
            "  specular relative MAE %.4f, frame/truth %.3f (the sun's radiance x traced "
            "visibility x the glTF BRDF's specular lobe, at the tracer's own first hits)\n",
            e.specularRelMae, e.specularMeanRatio);
        std::printf(
            "  reflection relative MAE %.4f, frame/truth %.3f (the sky x traced visibility over "
            "the glTF BRDF's specular lobe, %d rays; the truth's own noise %.4f)\n",
            e.reflectionRelMae, e.reflectionMeanRatio, ro.skyRays, ev.reflectionTruthNoise());
        std::printf(
            "  point lights relative MAE %.4f, frame/truth %.3f (composite less the composite "
            "without them, against a traced shadow ray to each light; the frame shadows them "
            "through the sun's visibility)\n",
            e.pointLightsRelMae, e.pointLightsMeanRatio);
        std::printf(
            "  final    PSNR %.2f dB, SSIM %.4f, FLIP %.4f (against the top-quality render)\n",
            e.finalPsnr, e.finalSsim, e.finalFlip);
        nlohmann::json truthJson = nlohmann::json::object();
        nlohmann::json convergenceJson = nlohmann::json::array();
        po.threads = ro.threads;
        // The scored final is written with or without a path-traced truth (with --spp 0 it is
        // what `bodhi compare` scores against a truth traced once).
        const Image lossless = finalRgb(frame);
        if (!output.empty()) writePng(output + "_final.png", lossless);
        if (po.samplesPerPixel > 0) {
            const PathTracer& tracer = ev.tracer();
            const float exposure = sc.desc.exposure;
            Image jpeg = [&] {
                const core::StageImage* fin = nullptr;
                for (const auto& st : frame.stages)
                    if (st.stage == core::Stage::Final) fin = &st;
                auto d = codec::decodeJpeg(
                    codec::encodeJpeg(fin->rgba8, fin->width, fin->height, sc.desc.jpegQuality));
                return rgb8ToImage(d.rgba8, d.width, d.height);
            }();
            const int bounces = po.bounces;
            for (int pass = 0; pass < (bounces > 1 ? 2 : 1); ++pass) {
                PathOptions p = po;
                p.bounces = pass == 0 ? 1 : bounces;
                const char* name = pass == 0 ? "direct" : "full";
                PathImage img = pass == 0 && !run.convergence.empty()
                                    ? convergedDirect(tracer, ev.setup(), p, run.convergence,
                                                      exposure, lossless, jpeg, convergenceJson)
                                    : tracer.render(ev.setup(), p);
                Image truth = displayImage(img.radiance, exposure);
                double noise = halfPsnr(img, exposure);
                if (pass == 0 && img.relief.meshes > 0)
                    std::printf(
                        "  relief   traced as geometry: %zu height-mapped mesh%s displaced into "
                        "%zu triangles, %.2f height-map texels a micro-edge%s\n",
                        img.relief.meshes, img.relief.meshes > 1 ? "es" : "", img.relief.triangles,
                        img.relief.texelsPerSegment,
                        img.relief.clamped ? " (coarsened to the budget)" : "");
                // The lossless frame's FLIP map is written beside the truth (white = most
                // different); its mean is the score.
                const Image flipLossless = flipMap(truth, lossless);
                const double fl = mean(flipLossless);
                double pl = psnr(truth, lossless), sl = ssim(truth, lossless);
                double pj = psnr(truth, jpeg), sj = ssim(truth, jpeg), fj = flip(truth, jpeg);
                std::printf(
                    "  final vs path-traced %s truth (%d spp, %d bounce%s, %.1f s, half-vs-half "
                    "%.1f dB, %zu dropped): lossless %.2f dB / SSIM %.4f / FLIP %.4f; JPEG %d "
                    "%.2f dB / SSIM %.4f / FLIP %.4f\n",
                    name, p.samplesPerPixel, p.bounces, p.bounces > 1 ? "s" : "", img.seconds,
                    noise, img.droppedSamples, pl, sl, fl, sc.desc.jpegQuality, pj, sj, fj);
                truthJson[name] = {{"samples_per_pixel", p.samplesPerPixel},
                                   {"bounces", p.bounces},
                                   {"seconds", img.seconds},
                                   {"half_vs_half_psnr", noise},
                                   {"dropped_samples", img.droppedSamples},
                                   {"lossless_psnr", pl},
                                   {"lossless_ssim", sl},
                                   {"lossless_flip", fl},
                                   {"jpeg_quality", sc.desc.jpegQuality},
                                   {"jpeg_psnr", pj},
                                   {"jpeg_ssim", sj},
                                   {"jpeg_flip", fj}};
                if (!output.empty()) {
                    writeExr(output + "_truth_" + name + ".exr", img.radiance);
                    writePng(output + "_truth_" + name + ".png", truth);
                    writePng(output + "_flip_" + name + ".png", flipLossless);
                }
            }
        }
        if (!output.empty()) {
            // The truths the frame was scored against (over the pixel's area when supersampled).
            const Image& shadowTruth = ev.shadowTruth(sc.desc.quality);
            const Image& aoTruth = ev.aoTruth(sc.desc.quality);
            writeExr(output + "_shadow.exr", shadowTruth);
            writeExr(output + "_ao.exr", aoTruth);
            writePng(output + "_shadow.png", shadowTruth);
            writePng(output + "_ao.png", aoTruth);
            writeExr(output + "_diffuse.exr", ev.diffuseTruth());
            writeExr(output + "_sky_visibility.exr", ref.skyVisibility);
            writeExr(output + "_specular.exr", ev.termTruths().specular);
            writeExr(output + "_reflection.exr", ev.termTruths().reflection);
            nlohmann::json j = {{"scene", sc.name},
                                {"width", sc.desc.width},
                                {"height", sc.desc.height},
                                {"quality", protocol::qualityToJson(sc.desc.quality)},
                                {"errors", toJson(e)},
                                {"ao_rays", side * side},
                                {"ao_std_err_mean", ref.aoStdErrMean},
                                {"sky_rays", ro.skyRays},
                                {"sky_visibility_std_err_mean", ref.skyVisibilityStdErrMean},
                                {"reflection_truth_noise", ev.reflectionTruthNoise()},
                                {"term_truth_pixels", ev.termTruthPixels()},
                                {"term_truth_pixels_are",
                                 "specular, reflection and point_lights figures: the pixels "
                                 "where both the frame's G-buffer and the truth's centre ray "
                                 "see the scene"},
                                {"term_truths_seconds", ev.termTruths().seconds},
                                {"ao_radius_world", ev.aoRadiusWorld()},
                                {"convergence", convergenceJson},
                                {"seconds", ref.seconds},
                                {"wall_seconds", wall()},
                                {"path_traced", truthJson}};
            std::ofstream(output + "_errors.json") << j.dump(2) << "\n";
            std::printf(
                "wrote %s_{shadow,ao,diffuse,sky_visibility,specular,reflection}.exr and "
                "%s_errors.json\n",
                output.c_str(), output.c_str());
        }
        std::printf("done in %.1f s wall\n", wall());
    } catch (const std::exception& ex) {
        std::fprintf(stderr, "bodhi reference: %s\n", ex.what());
        return 1;
    }
    return 0;
}

}  // namespace bodhi::accuracy
