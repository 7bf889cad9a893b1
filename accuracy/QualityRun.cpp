#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "accuracy/AutoQuality.h"
#include "accuracy/CommandArgs.h"
#include "accuracy/Commands.h"
#include "accuracy/JsonOut.h"
#include "accuracy/StressScenes.h"
#include "accuracy/Sweep.h"
#include "protocol/Paths.h"

#ifndef BODHI_SOURCE_DIR
#define BODHI_SOURCE_DIR "."
#endif

namespace bodhi::accuracy {
namespace {

const char* kUsage = R"(usage: bodhi quality [options]
  --scenes LIST           comma-separated: default, stacked, thin, grazing (default: all four)
  --size WxH              frame size (default 320x180)
  --repeats N             renders per setting; the fastest is kept (default 3)
  --ao-rays N             reference AO rays per pixel (default 256)
  --threads N             reference tracing threads (default 2)
  --target-shadow X --target-bleed X --target-ao X --target-diffuse X
  --target-psnr DB --target-ssim X
                          the error target quality=auto meets (see accuracy/AutoQuality.h)
  --out DIR               output folder (default quality-out): quality.csv, quality.json,
                          auto_<scene>.json, quality_<scene>.svg/.png
  --cost gpu|cpu          what a setting costs: summed GPU timer queries (default), or the
                          process CPU time of the frame (llvmpipe on a shared machine)
  --no-plot               skip the chart (it runs tools/plot_quality.py with python3)
  --progress              progress counters on stderr even when it is not a terminal
                          (on a terminal they are always shown, redrawn in place)
)";

nlohmann::json autoJson(const std::string& scene, const std::string& label, const ErrorTarget& t,
                        const AutoChoice& c, const SweepRow& start, const SweepRow* measured) {
    nlohmann::json j = {{"scene", scene},
                        {"target", label},
                        {"bounds",
                         {{"shadowMae", t.shadowMae},
                          {"shadowDarkButLit", t.shadowDarkButLit},
                          {"aoMae", t.aoMae},
                          {"diffuseRelMae", t.diffuseRelMae},
                          {"finalMinPsnr", t.finalMinPsnr},
                          {"finalMinSsim", t.finalMinSsim}}},
                        {"quality", toJson(c.quality)},
                        {"jpegQuality", c.jpegQuality},
                        {"resolutionScale", c.resolutionScale},
                        {"metAll", c.metAll},
                        {"predictedCostMs", c.predictedCostMs},
                        {"startCostMs", start.costMs},
                        {"startErrors", toJson(start.errors)},
                        {"notes", c.notes}};
    if (measured)
        j["measured"] = {{"costMs", measured->costMs},
                         {"errors", toJson(measured->errors)},
                         {"meetsTarget", meets(measured->errors, t)}};
    return j;
}

// Renders the auto choice once (JPEG and resolution scale included) to check the combination.
SweepRow measureChoice(const Evaluator& ev, const AutoChoice& c, int repeats, bool costFromCpu) {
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
    protocol::FrameDesc d = sc.desc;
    d.width = std::max(16, int(std::lround(sc.desc.width * c.resolutionScale)));
    d.height = std::max(16, int(std::lround(sc.desc.height * c.resolutionScale)));
    protocol::FrameImage frame = timedRender(ev, d, repeats, row.gpuMs, row.cpuMs);
    row.costMs = costFromCpu ? row.cpuMs : row.gpuMs;
    row.errors = ev.score(frame, c.quality.ssaoRadius);
    // Checked as it would be sent: the final term after the chosen JPEG quality.
    row.costMs += scoreJpeg(ev, frame, c.jpegQuality, row.errors);
    return row;
}

}  // namespace

int qualityCommand(int argc, char** argv) {
    protocol::FrameDesc base;
    base.width = 320;
    base.height = 180;
    std::vector<std::string> scenes = {"default", "stacked", "thin", "grazing"};
    std::string outDir = "quality-out";
    SweepOptions so;
    ReferenceOptions ro;
    ErrorTarget target;
    bool plot = true;
    try {
        std::vector<std::string> args(argv + 1, argv + argc);
        for (std::size_t i = 0; i < args.size(); ++i) {
            const std::string& a = args[i];
            auto val = [&]() -> const std::string& {
                if (i + 1 >= args.size()) throw cli::UsageError(a + " needs a value");
                return args[++i];
            };
            if (a == "--help" || a == "-h") {
                std::fputs(kUsage, stdout);
                return 0;
            } else if (a == "--scenes")
                scenes = cli::split(val());
            else if (a == "--size")
                cli::size(val(), base);
            else if (a == "--repeats")
                so.repeats = int(cli::number(a, val(), 1, 100));
            else if (a == "--ao-rays")
                ro.aoRays = int(cli::number(a, val(), 1, 65536));
            else if (a == "--threads")
                ro.threads = int(cli::number(a, val(), 1, 256));
            else if (a == "--target-shadow")
                target.shadowMae = cli::number(a, val(), -1, 1);
            else if (a == "--target-bleed")
                target.shadowDarkButLit = cli::number(a, val(), -1, 1);
            else if (a == "--target-ao")
                target.aoMae = cli::number(a, val(), -1, 1);
            else if (a == "--target-diffuse")
                target.diffuseRelMae = cli::number(a, val(), -1, 10);
            else if (a == "--target-psnr")
                target.finalMinPsnr = cli::number(a, val(), -1, 200);
            else if (a == "--target-ssim")
                target.finalMinSsim = cli::number(a, val(), -1, 1);
            else if (a == "--out")
                outDir = val();
            else if (a == "--no-plot")
                plot = false;
            else if (a == "--progress")
                setProgressMode(ProgressMode::Always);
            else if (a == "--cost") {
                std::string v = val();
                if (v != "gpu" && v != "cpu") throw cli::UsageError("--cost takes gpu or cpu");
                so.costFromCpu = v == "cpu";
            } else
                throw cli::UsageError("unknown option '" + a + "'");
        }
        for (const auto& s : scenes)
            if (s != "default" && std::find(stressSceneNames().begin(), stressSceneNames().end(),
                                            s) == stressSceneNames().end())
                throw cli::UsageError("unknown scene '" + s + "'");
    } catch (const cli::UsageError& e) {
        std::fprintf(stderr, "bodhi quality: %s\n%s", e.what(), kUsage);
        return 2;
    }
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const auto wall0 = std::chrono::steady_clock::now();
    try {
        std::filesystem::create_directories(outDir + "/scenes");
        std::string assetDir = render::resolveAssetDir("");
        std::vector<SweepRow> all;
        for (const auto& name : scenes) {
            SceneCase sc;
            if (name == "default") {
                sc.name = "default";
                sc.desc = base;
            } else {
                std::string path = outDir + "/scenes/" + name + ".glb";
                writeStressScene(name, path);
                sc = stressSceneCase(name, path, base);
            }
            std::fprintf(stderr, "bodhi quality: scene '%s'\n", name.c_str());
            render::RendererOptions opts;
            opts.scenePath = sc.scenePath;
            opts.log = false;
            render::Renderer renderer(opts);
            ReferenceOptions r = ro;
            r.aoRadius = sc.desc.quality.ssaoRadius;
            Evaluator ev(renderer, sc, assetDir, r);
            auto rows = runSweep(ev, so);
            all.insert(all.end(), rows.begin(), rows.end());
            const SweepRow& start = rows.front();
            // Two targets: the one asked for, and "as good as the defaults": each term no worse
            // than 5% over the starting quality's own error (cheaper settings that lose nothing).
            ErrorTarget same;
            same.shadowMae = start.errors.shadowMae * 1.05;
            same.shadowDarkButLit = start.errors.shadowDarkButLit * 1.05 + 1e-4;
            same.aoMae = start.errors.aoMae * 1.05;
            same.diffuseRelMae = start.errors.diffuseRelMae * 1.05;
            // The final image is checked as sent, after JPEG: its bounds come from the sweep's
            // JPEG row at the starting JPEG quality.
            TermErrors sent = start.errors;
            for (const auto& row : rows)
                if (row.knob == "jpegQuality" && int(row.value) == start.jpegQuality)
                    sent = row.errors;
            same.finalMinPsnr = sent.finalPsnr - 0.5;
            same.finalMinSsim = sent.finalSsim - 0.002;
            nlohmann::json choices = nlohmann::json::array();
            for (const auto& [label, t] :
                 {std::pair<std::string, ErrorTarget>{"asked", target},
                  std::pair<std::string, ErrorTarget>{"as-default", same}}) {
                SweepRow m;
                AutoChoice c = autoQualityChecked(
                    t, rows, sc.name,
                    [&](const AutoChoice& ch) {
                        return measureChoice(ev, ch, so.repeats, so.costFromCpu);
                    },
                    m);
                choices.push_back(autoJson(sc.name, label, t, c, start, &m));
                std::fprintf(stderr, "  auto (%s): %.1f ms (start %.1f ms), meets target: %s\n",
                             label.c_str(), m.costMs, start.costMs,
                             meets(m.errors, t) ? "yes" : "no");
            }
            std::ofstream(outDir + "/auto_" + sc.name + ".json") << choices.dump(2) << "\n";
            writeCsv(outDir + "/quality.csv", all);  // after each scene: a long run keeps its data
        }
        writeJson(outDir + "/quality.json", all);
        std::printf(
            "wrote %s/quality.csv, %s/quality.json and auto_<scene>.json (%.1f s wall)\n",
            outDir.c_str(), outDir.c_str(),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
        if (plot) {
            // Debian's python3 has python3-matplotlib; a pyenv shim earlier on PATH may not.
            const char* env = std::getenv("BODHI_PYTHON");
            std::string py = env && *env                                   ? env
                             : std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3"
                                                                           : "python3";
            const std::string script = protocol::dataPath(
                "plot_quality.py", std::string(BODHI_SOURCE_DIR) + "/tools/plot_quality.py");
            std::string cmd =
                py + " '" + script + "' '" + outDir + "/quality.csv' '" + outDir + "'";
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
