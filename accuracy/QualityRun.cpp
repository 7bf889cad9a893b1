#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "accuracy/AutoQuality.h"
#include "accuracy/Commands.h"
#include "accuracy/JsonOut.h"
#include "accuracy/StressScenes.h"
#include "accuracy/Sweep.h"
#include "core/Paths.h"

#ifndef BODHI_SOURCE_DIR
#define BODHI_SOURCE_DIR "."
#endif

namespace bodhi::accuracy {
namespace {

nlohmann::json autoJson(const SceneCase& sc, const std::string& label, const ErrorTarget& t,
                        const AutoChoice& c, const SweepRow& start, const SweepRow* measured) {
    // width x height: the frame size measured, which quality=auto matches a frame's size to.
    nlohmann::json j = {{"scene", sc.name},
                        {"target", label},
                        {"width", sc.desc.width},
                        {"height", sc.desc.height},
                        {"bounds",
                         {{"shadow_mae", t.shadowMae},
                          {"shadow_dark_but_lit", t.shadowDarkButLit},
                          {"ao_mae", t.aoMae},
                          {"diffuse_rel_mae", t.diffuseRelMae},
                          {"final_min_psnr", t.finalMinPsnr},
                          {"final_min_ssim", t.finalMinSsim}}},
                        {"met_all", c.metAll},
                        {"predicted_cost_ms", c.predictedCostMs},
                        {"cost_noise_ms", c.costNoiseMs},
                        {"start_cost_ms", start.costMs},
                        {"start_errors", toJson(start.errors)},
                        {"notes", c.notes}};
    j = withSettings(std::move(j), c.quality, c.jpegQuality, c.resolutionScale);
    if (measured)
        j["measured"] = {{"cost_ms", measured->costMs},
                         {"errors", toJson(measured->errors)},
                         {"meets_target", meets(measured->errors, t)}};
    return j;
}

// Renders the auto choice once (JPEG and resolution scale included) to check the combination.
SweepRow measureChoice(const Evaluator& ev, const AutoChoice& c, const SweepOptions& so) {
    SceneCase sc = ev.sceneCase();
    sc.desc.quality = c.quality;
    sc.desc.jpegQuality = c.jpegQuality;
    // Reuse the sweep's scoring of single settings: a one-setting "sweep" of the combination.
    SweepRow row;
    row.scene = sc.name;
    row.knob = "auto";
    row.quality = c.quality;
    row.jpegQuality = c.jpegQuality;
    row.resolutionScale = c.resolutionScale;
    core::FrameDesc d = sc.desc;
    d.width = std::max(16, int(std::lround(sc.desc.width * c.resolutionScale)));
    d.height = std::max(16, int(std::lround(sc.desc.height * c.resolutionScale)));
    core::FrameImage frame = timedRender(ev, d, so, row.gpuMs, row.cpuMs);
    row.costMs = so.costFromCpu ? row.cpuMs : row.gpuMs;
    row.errors = ev.score(frame, c.quality);
    // Checked as it would be sent: the final term after the chosen JPEG quality (the GPU cost
    // has the GPU encoder's time in it already).
    const double encodeMs = scoreJpeg(ev, frame, c.jpegQuality, row.errors);
    if (so.costFromCpu) row.costMs += encodeMs;
    return row;
}

// The second target beside the one asked for, "as good as the defaults": each term no worse than
// 5% over the starting quality's own error (cheaper settings that lose nothing). The final image
// is checked as sent, after JPEG: its bounds come from the sweep's JPEG row at the starting JPEG
// quality. rows.front() is the starting quality.
ErrorTarget asDefaultTarget(const std::vector<SweepRow>& rows) {
    const SweepRow& start = rows.front();
    ErrorTarget same;
    same.shadowMae = start.errors.shadowMae * 1.05;
    same.shadowDarkButLit = start.errors.shadowDarkButLit * 1.05 + 1e-4;
    same.aoMae = start.errors.aoMae * 1.05;
    same.diffuseRelMae = start.errors.diffuseRelMae * 1.05;
    TermErrors sent = start.errors;
    for (const auto& row : rows)
        if (row.knob == "jpeg_quality" && int(row.value) == start.jpegQuality) sent = row.errors;
    same.finalMinPsnr = sent.finalPsnr - 0.5;
    same.finalMinSsim = sent.finalSsim - 0.002;
    return same;
}

}  // namespace

int runQuality(const QualityRun& run) {
    const core::FrameDesc& base = run.base;
    const std::string& outDir = run.outDir;
    const SweepOptions& so = run.sweep;
    const ReferenceOptions& ro = run.reference;
    const ErrorTarget& target = run.target;
    for (const auto& s : run.scenes)
        if (s != "default" && std::find(stressSceneNames().begin(), stressSceneNames().end(), s) ==
                                  stressSceneNames().end()) {
            std::fprintf(stderr, "bodhi quality: unknown scene '%s'\n", s.c_str());
            return 2;
        }
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const auto wall0 = std::chrono::steady_clock::now();
    std::vector<std::pair<int, int>> sizes = run.sizes;
    if (sizes.empty()) sizes.emplace_back(base.width, base.height);
    // One size keeps the single-folder layout; several get a folder each for their sweep data.
    const auto dirOf = [&](std::size_t i, const std::string& root) {
        return sizes.size() == 1 ? root
                                 : root + "/" + std::to_string(sizes[i].first) + "x" +
                                       std::to_string(sizes[i].second);
    };
    // An earlier run's rows of one scene at one size, in place of a sweep.
    const auto sweptRows = [&](std::size_t i, const std::string& scene) {
        const std::string path = dirOf(i, run.fromSweep) + "/quality.csv";
        if (!std::filesystem::exists(path)) throw std::runtime_error("no sweep at " + path);
        std::vector<SweepRow> rows;
        for (auto& r : readCsv(path))
            if (r.scene == scene) rows.push_back(std::move(r));
        if (rows.empty() || rows.front().knob != "default")
            throw std::runtime_error(path + " has no sweep of scene '" + scene +
                                     "' (its first row must be the 'default' one)");
        return rows;
    };
    try {
        std::filesystem::create_directories(outDir + "/scenes");
        for (std::size_t i = 0; i < sizes.size(); ++i)
            std::filesystem::create_directories(dirOf(i, outDir));
        std::string assetDir = render::resolveAssetDir("", core::dataDir());
        std::vector<std::vector<SweepRow>> all(sizes.size());
        for (const auto& name : run.scenes) {
            SceneCase sceneCase;
            if (name == "default") {
                sceneCase.name = "default";
                sceneCase.desc = base;
            } else {
                std::string path = outDir + "/scenes/" + name + ".glb";
                writeStressScene(name, path);
                sceneCase = stressSceneCase(name, path, base);
            }
            render::RendererOptions opts;
            opts.scenePath = sceneCase.scenePath;
            opts.log = false;
            render::Renderer renderer(opts);
            nlohmann::json choices = nlohmann::json::array();
            for (std::size_t si = 0; si < sizes.size(); ++si) {
                SceneCase sc = sceneCase;
                sc.desc.width = sizes[si].first;
                sc.desc.height = sizes[si].second;
                std::fprintf(stderr, "bodhi quality: scene '%s' at %dx%d\n", name.c_str(),
                             sc.desc.width, sc.desc.height);
                ReferenceOptions r = ro;
                r.aoRadius = sc.desc.quality.ssaoRadius;
                Evaluator ev(renderer, sc, assetDir, r);
                auto rows = run.fromSweep.empty() ? runSweep(ev, so) : sweptRows(si, sc.name);
                all[si].insert(all[si].end(), rows.begin(), rows.end());
                const SweepRow& start = rows.front();
                const ErrorTarget same = asDefaultTarget(rows);
                for (const auto& [label, t] :
                     {std::pair<std::string, ErrorTarget>{"asked", target},
                      std::pair<std::string, ErrorTarget>{"as-default", same}}) {
                    SweepRow m;
                    AutoChoice c = autoQualityChecked(
                        t, rows, sc.name,
                        [&](const AutoChoice& ch) { return measureChoice(ev, ch, so); }, m);
                    choices.push_back(autoJson(sc, label, t, c, start, &m));
                    choices.back()["final_reference"] = finalReferenceName(r);
                    std::fprintf(stderr, "  auto (%s): %.3f ms (start %.3f ms), meets target: %s\n",
                                 label.c_str(), m.costMs, start.costMs,
                                 meets(m.errors, t) ? "yes" : "no");
                }
                // After each scene and size: a long run keeps its data.
                writeCsv(dirOf(si, outDir) + "/quality.csv", all[si]);
            }
            std::ofstream(outDir + "/auto_" + name + ".json") << choices.dump(2) << "\n";
        }
        for (std::size_t i = 0; i < sizes.size(); ++i)
            writeJson(dirOf(i, outDir) + "/quality.json", all[i]);
        std::printf(
            "wrote quality.csv and quality.json in %s%s, and %s/auto_<scene>.json "
            "(%.1f s wall)\n",
            outDir.c_str(), sizes.size() == 1 ? "" : "/WxH (a folder per size)", outDir.c_str(),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
        for (std::size_t i = 0; run.plot && i < sizes.size(); ++i) {
            // Debian's python3 has python3-matplotlib; a pyenv shim earlier on PATH may not.
            const char* env = std::getenv("BODHI_PYTHON");
            std::string py = env && *env                                   ? env
                             : std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3"
                                                                           : "python3";
            const std::string script =
                core::dataPath(core::dataDir(), "plot_quality.py",
                                   std::string(BODHI_SOURCE_DIR) + "/tools/plot_quality.py");
            std::string cmd = py + " '" + script + "' '" + dirOf(i, outDir) + "/quality.csv' '" +
                              dirOf(i, outDir) + "' '" + finalReferenceName(ro) + "'";
            if (std::system(cmd.c_str()) != 0)
                std::fprintf(stderr,
                             "bodhi quality: the chart failed (is python3-matplotlib "
                             "installed?); the CSV is complete\n");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bodhi quality: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace bodhi::accuracy
