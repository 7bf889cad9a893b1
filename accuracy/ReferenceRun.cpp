#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "accuracy/Commands.h"
#include "accuracy/Evaluation.h"
#include "accuracy/ImageFiles.h"
#include "accuracy/JsonOut.h"
#include "accuracy/PathTracer.h"
#include "accuracy/StressScenes.h"
#include "codec/ImageCodec.h"

namespace bodhi::accuracy {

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
        std::string assetDir = render::resolveAssetDir("");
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
        auto frame = ev.render(sc.desc);
        TermErrors e = ev.score(frame, sc.desc.quality);
        int side = int(std::lround(std::sqrt(double(ro.aoRays))));
        std::printf(
            "reference of '%s' at %dx%d: %.1f s wall so far (ray-traced truth %.1f s of it) on "
            "%d threads\n",
            sc.name.c_str(), sc.desc.width, sc.desc.height, wall(), ref.seconds, ro.threads);
        std::printf(
            "  its own noise: shadow exact (one ray to a directional light); ao %d rays, "
            "mean standard error %.4f (worst pixel <= %.4f); irradiance table relative "
            "error mean %.2e, max %.2e\n",
            side * side, ref.aoStdErrMean, ref.aoStdErrMax, ref.irradianceMeanRelError,
            ref.irradianceMaxRelError);
        std::printf(
            "  shadow   MAE (N.L-weighted) %.4f, lit-but-dark %.2f%%, dark-but-lit (bleeding) "
            "%.2f%%\n",
            e.shadowMae, 100 * e.shadowLitButDark, 100 * e.shadowDarkButLit);
        std::printf("  ssao     MAE %.4f, RMSE %.4f\n", e.aoMae, e.aoRmse);
        std::printf("  diffuse  relative MAE %.4f (irradiance map against brute force)\n",
                    e.diffuseRelMae);
        std::printf(
            "  final    PSNR %.2f dB, SSIM %.4f, FLIP %.4f (against the top-quality render)\n",
            e.finalPsnr, e.finalSsim, e.finalFlip);
        nlohmann::json truthJson = nlohmann::json::object();
        po.threads = ro.threads;
        if (po.samplesPerPixel > 0) {
            PathTracer tracer(ev.cpuScene(), ev.rays(), ev.sky());
            const float exposure = sc.desc.exposure;
            Image lossless = finalRgb(frame);
            Image jpeg = [&] {
                const protocol::StageImage* fin = nullptr;
                for (const auto& st : frame.stages)
                    if (st.stage == protocol::Stage::Final) fin = &st;
                auto d = codec::decodeJpeg(
                    codec::encodeJpeg(fin->rgba8, fin->width, fin->height, sc.desc.jpegQuality));
                return rgb8ToImage(d.rgba8, d.width, d.height);
            }();
            if (!output.empty()) writePng(output + "_final.png", lossless);
            const int bounces = po.bounces;
            for (int pass = 0; pass < (bounces > 1 ? 2 : 1); ++pass) {
                PathOptions p = po;
                p.bounces = pass == 0 ? 1 : bounces;
                const char* name = pass == 0 ? "direct" : "full";
                PathImage img = tracer.render(ev.setup(), p);
                Image truth = displayImage(img.radiance, exposure);
                double noise = halfPsnr(img, exposure);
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
            writeExr(output + "_diffuse.exr",
                     diffuseTruth(stageImage(frame, protocol::Stage::Diffuse, 3), ev.gbuffer(),
                                  ev.irradianceMap(), ref.irradiance));
            nlohmann::json j = {{"scene", sc.name},
                                {"width", sc.desc.width},
                                {"height", sc.desc.height},
                                {"quality", protocol::qualityToJson(sc.desc.quality)},
                                {"errors", toJson(e)},
                                {"ao_rays", side * side},
                                {"ao_std_err_mean", ref.aoStdErrMean},
                                {"irradiance_max_rel_error", ref.irradianceMaxRelError},
                                {"irradiance_mean_rel_error", ref.irradianceMeanRelError},
                                {"seconds", ref.seconds},
                                {"wall_seconds", wall()},
                                {"path_traced", truthJson}};
            std::ofstream(output + "_errors.json") << j.dump(2) << "\n";
            std::printf("wrote %s_{shadow,ao,diffuse}.exr and %s_errors.json\n", output.c_str(),
                        output.c_str());
        }
        std::printf("done in %.1f s wall\n", wall());
    } catch (const std::exception& ex) {
        std::fprintf(stderr, "bodhi reference: %s\n", ex.what());
        return 1;
    }
    return 0;
}

}  // namespace bodhi::accuracy
