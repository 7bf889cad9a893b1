// `bodhi compare`: the flags of accuracy::runCompare.
#include <memory>

#include "accuracy/Commands.h"
#include "app/AccuracyCommands.h"

namespace bodhi::app {

Command addCompareCommand(CLI::App& root) {
    auto run = std::make_shared<accuracy::CompareRun>();
    accuracy::CompareRun& c = *run;
    CLI::App* app = root.add_subcommand(
        "compare",
        "score an image against a reference: PSNR, SSIM and FLIP, as bodhi reference scores the "
        "final image (e.g. a served frame against its path-traced truth)");
    app->add_option("truth", c.truth, "the reference image (PNG or JPEG)")
        ->required()
        ->check(CLI::ExistingFile);
    app->add_option("test", c.test, "the image to score, of the same size (PNG or JPEG)")
        ->required()
        ->check(CLI::ExistingFile);
    app->add_option("--flip-map", c.flipMap, "write the per-pixel FLIP map here (PNG; 1 = white)");
    app->add_option("--ppd", c.pixelsPerDegree,
                    "FLIP's viewer: pixels per degree of visual angle (default: 0.7 m from a 0.7 m "
                    "wide 3840-pixel monitor)")
        ->check(CLI::Range(1.0, 1000.0))
        ->capture_default_str();
    app->add_option("--jpeg", c.jpegQuality,
                    "score the test image as it decodes after JPEG at this quality (libjpeg-turbo, "
                    "4:2:0), as a session would send it")
        ->check(CLI::Range(1, 100));
    app->add_flag("--json", c.json, "one JSON object on stdout (psnr null for identical images)");
    return {app, [run] { return accuracy::runCompare(*run); }};
}

}  // namespace bodhi::app
