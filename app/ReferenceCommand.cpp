// `bodhi reference`: the flags of accuracy::runReference.
#include <memory>

#include "accuracy/Commands.h"
#include "accuracy/StressScenes.h"
#include "app/AccuracyCommands.h"

namespace bodhi::app {

void addReferenceOptions(CLI::App& app, accuracy::ReferenceOptions& options) {
    app.add_option("--ao-rays", options.aoRays, "reference AO rays per pixel, rounded to a square")
        ->check(CLI::Range(1, 65536))
        ->capture_default_str();
    app.add_option(
           "--sky-rays", options.skyRays,
           "reference sky-light rays per pixel (sky occlusion, diffuse and reflection truths)")
        ->check(CLI::Range(2, 65536))
        ->capture_default_str();
    app.add_option("--threads", options.threads, "reference tracing threads")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    app.add_flag_callback(
        "--progress", [] { accuracy::setProgressMode(accuracy::ProgressMode::Always); },
        "progress counters on stderr even when it is not a terminal (on a terminal they are "
        "always shown, redrawn in place)");
}

Command addReferenceCommand(CLI::App& root) {
    auto run = std::make_shared<accuracy::ReferenceRun>();
    // The camera, when any of its flags is given (else the scene's framing camera).
    struct CameraFlags {
        core::Camera camera;
        bool given = false;
    };
    auto cam = std::make_shared<CameraFlags>();
    accuracy::ReferenceRun& r = *run;
    r.scene.name = "default";
    r.scene.desc.width = 320;
    r.scene.desc.height = 180;
    r.path.bounces = 4;
    CLI::App* app = root.add_subcommand(
        "reference",
        "ray-trace the truth of each term (shadow, sky occlusion, SSAO, diffuse, specular, "
        "reflection, point lights) and of the final, score the renderer");
    app->add_option_function<std::string>(
        "--scene",
        [&r](const std::string& v) {
            r.scene.scenePath = v;
            r.scene.name = "scene";
        },
        "glTF scene (default: the built-in dragon scene)");
    std::vector<std::string> stress(accuracy::stressSceneNames().begin(),
                                    accuracy::stressSceneNames().end());
    app->add_option("--stress", r.stress, "a generated stress scene instead")
        ->check(CLI::IsMember(stress));
    addSizeOption(*app, r.scene.desc, "frame size");
    app->add_option("--sky", r.scene.desc.sky, "environment (default: the renderer's default sky)");
    addCameraOptions(*app, cam->camera, cam->given);
    addVec3Option(*app, "--light-dir", r.scene.desc.light.direction,
                  "direction the sun's light travels");
    {
        using namespace core::field;
        app->add_option(std::string(kPointLightCount.flag), r.scene.desc.pointLights.count,
                        fieldHelp(kPointLightCount))
            ->capture_default_str();
        app->add_option(std::string(kExposure.flag), r.scene.desc.exposure, fieldHelp(kExposure))
            ->capture_default_str();
    }
    addReferenceOptions(*app, r.reference);
    app->add_option("--spp", r.path.samplesPerPixel,
                    "path-traced final truth: samples per pixel (0 = none: the final is still scored against the top-quality render and written to PREFIX_final.png)")
        ->check(CLI::Range(0, 1 << 16))
        ->capture_default_str();
    app->add_option("--convergence", r.convergence,
                    "samples per pixel at which the direct truth is scored on its way to --spp "
                    "(e.g. 16,64,256): the final's SSIM and the truth's half-vs-half PSNR at "
                    "each, and the SSIM extrapolated to infinitely many samples")
        ->delimiter(',')
        ->check(CLI::Range(1, 1 << 16));
    app->add_option("--bounces", r.path.bounces,
                    "path vertices of the full truth (4: 3 interreflections); the "
                    "direct-lighting truth (1) is always traced beside it")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    app->add_option("--temporal-frames", r.temporalFrames,
                    "score the last of N temporal frames (quality.temporal taa, one history) "
                    "rendered along a camera orbit that ends at the view (0: one frame as asked)")
        ->check(CLI::Range(0, 10000))
        ->capture_default_str();
    addOrbitOption(*app, r.orbitDegPerS);
    addQualityOptions(*app, r.scene.desc.quality);
    app->add_option("-o,--output", r.output,
                    "writes PREFIX_{shadow,ao,diffuse,sky_visibility,specular,reflection}.exr "
                    "(truth), PNG views of "
                    "shadow and ao, "
                    "PREFIX_truth_{direct,full}.{exr,png} (path-traced final), PREFIX_final.png "
                    "(the renderer's), PREFIX_flip_{direct,full}.png (its FLIP map against each "
                    "truth) and PREFIX_errors.json")
        ->type_name("PREFIX");
    app->footer(environmentHelp());
    return {app, [run, cam] {
                if (cam->given) run->scene.desc.camera = cam->camera;
                validateDesc(run->scene.desc);
                return accuracy::runReference(*run);
            }};
}

}  // namespace bodhi::app
