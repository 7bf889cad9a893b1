// `bodhi quality`: the flags of accuracy::runQuality.
#include <memory>

#include "accuracy/Commands.h"
#include "accuracy/StressScenes.h"
#include "app/AccuracyCommands.h"
#include "core/AutoQualityTable.h"

namespace bodhi::app {

Command addQualityCommand(CLI::App& root) {
    auto run = std::make_shared<accuracy::QualityRun>();
    accuracy::QualityRun& q = *run;
    q.base.width = core::kUnsizedEntryWidth;
    q.base.height = core::kUnsizedEntryHeight;
    CLI::App* app = root.add_subcommand(
        "quality", "sweep the quality knobs against the reference: CSV, chart, quality=auto table");
    std::vector<std::string> scenes(accuracy::stressSceneNames().begin(),
                                    accuracy::stressSceneNames().end());
    scenes.insert(scenes.begin(), "default");
    app->add_option("--scenes", q.scenes, "scenes to sweep (default: all)")
        ->delimiter(',')
        ->check(CLI::IsMember(scenes))
        ->type_name("LIST");
    addSizeOption(*app, q.base, "frame size");
    addSizesOption(*app, q.sizes,
                   "several frame sizes, each swept against its own reference (in place of "
                   "--size): CSV, JSON and chart per size under OUT/WxH/, one auto_<scene>.json "
                   "with a choice per size (quality=auto takes the nearest size)");
    app->add_option("--repeats", q.sweep.repeats, "renders per setting; the fastest is kept")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    addReferenceOptions(*app, q.reference);
    app->add_option("--temporal-frames", q.sweep.temporalFrames,
                    "a temporal row (temporal taa, render_scale) is scored on the last of N "
                    "frames in one history, run up along --orbit-deg-s")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    addOrbitOption(*app, q.sweep.orbitDegPerS);
    app->add_option(
           "--truth-spp", q.reference.finalTruthSpp,
           "score the final term against the path-traced direct-lighting truth at N "
           "samples a pixel (0: against the top-quality render, which measures "
           "convergence and cannot credit supersampling, so supersample is swept only with N > 0)")
        ->check(CLI::Range(0, 65536))
        ->capture_default_str();
    app->add_option("--knobs", q.sweep.knobs,
                    "knobs to sweep (default: all; the auto_<scene>.json of a partial sweep only "
                    "chooses among those)")
        ->delimiter(',')
        ->check(CLI::IsMember(accuracy::knobNames()))
        ->type_name("LIST");
    // The sweep's starting point (every scene's), e.g. --shadow-filter evsm.
    addQualityOptions(*app, q.base.quality);
    const char* kTarget = "Error target quality=auto meets (accuracy/AutoQuality.h; <0: unchecked)";
    auto target = [&](const char* flag, double& v, double hi, const char* help) {
        app->add_option(flag, v, help)
            ->check(CLI::Range(-1.0, hi))
            ->capture_default_str()
            ->group(kTarget);
    };
    target("--target-shadow", q.target.shadowMae, 1, "shadow MAE at most");
    target("--target-bleed", q.target.shadowDarkButLit, 1, "dark-but-lit fraction at most");
    target("--target-ao", q.target.aoMae, 1, "AO MAE at most");
    target("--target-diffuse", q.target.diffuseRelMae, 10, "diffuse relative MAE at most");
    target("--target-psnr", q.target.finalMinPsnr, 200, "final PSNR (dB) at least");
    target("--target-ssim", q.target.finalMinSsim, 1, "final SSIM at least");
    app->add_option("--out", q.outDir,
                    "output folder: quality.csv, quality.json, auto_<scene>.json, "
                    "quality_<scene>.svg/.png")
        ->capture_default_str();
    app->add_option_function<std::string>(
           "--cost", [&q](const std::string& v) { q.sweep.costFromCpu = v == "cpu"; },
           "what a setting costs: the GPU ms of the frame as served (gpu, default: the final "
           "stage as GPU JPEG, the fastest of --repeats after --cost-warmup-ms of unmeasured "
           "ones), or the process CPU time of the scoring render (cpu: llvmpipe on a shared "
           "machine)")
        ->check(CLI::IsMember({"gpu", "cpu"}));
    app->add_option("--cost-warmup-ms", q.sweep.costWarmupMs,
                    "GPU cost: each setting renders unmeasured this long first, so the GPU's "
                    "clocks are up again after the scoring (at least --repeats renders)")
        ->check(CLI::Range(0.0, 60000.0))
        ->capture_default_str();
    app->add_option("--from-sweep", q.fromSweep,
                    "no sweep: read each size's rows from DIR, an earlier run's --out at the same "
                    "sizes and scenes (DIR/quality.csv, or DIR/WxH/quality.csv with --sizes), and "
                    "only choose and measure the quality=auto entries (a new target, no "
                    "re-measuring)")
        ->check(CLI::ExistingDirectory);
    app->add_flag_callback(
        "--no-plot", [&q] { q.plot = false; },
        "skip the chart (it runs tools/plot_quality.py with python3)");
    app->footer(environmentHelp() +
                "  BODHI_PYTHON   the python3 that draws the chart (default /usr/bin/python3)\n");
    return {app, [run] {
                validateDesc(run->base);
                return accuracy::runQuality(*run);
            }};
}

}  // namespace bodhi::app
