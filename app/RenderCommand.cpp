#include "app/RenderCommand.h"

#include <memory>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "accuracy/Metrics.h"
#include "codec/ImageCodec.h"
#include "core/Knobs.h"
#include "core/Paths.h"
#include "protocol/AutoQualityJson.h"
#include "protocol/Json.h"
#include "renderer/Renderer.h"
#include "server/FrameEncoder.h"
#include "server/FrameJob.h"

namespace bodhi::app {
namespace {
using core::Stage;

std::string withStage(const std::string& path, Stage s, bool several) {
    if (!several) return path;
    auto dot = path.rfind('.');
    return path.substr(0, dot) + "_" + std::string(core::stageName(s)) + path.substr(dot);
}

std::string extension(const std::string& path) {
    auto dot = path.rfind('.');
    std::string e = dot == std::string::npos ? "" : path.substr(dot + 1);
    std::transform(e.begin(), e.end(), e.begin(), ::tolower);
    return e;
}

/// The file format a path's extension names (checked by the caller: png, jpg/jpeg or exr).
core::ImageFormat formatOf(const std::string& path) {
    const std::string e = extension(path);
    return e == "png"   ? core::ImageFormat::Png
           : e == "exr" ? core::ImageFormat::Exr
                        : core::ImageFormat::Jpeg;
}

/// `img` as the file `path` names, through the server's encoder (the GPU's JPEG as it is).
std::vector<std::uint8_t> encodeFile(const std::string& path, const core::StageImage& img,
                                     core::Encoding enc) {
    enc.format = formatOf(path);
    std::vector<std::uint8_t> out;
    server::FrameEncoder().encode(img, enc, [&](std::span<const std::uint8_t> bytes) {
        out.assign(bytes.begin(), bytes.end());
    });
    return out;
}

struct OutputFile {
    std::string path, what;
    std::vector<std::uint8_t> bytes;
};

/// GPU ms per pass over --repeat frames, in the first frame's pass order, with the frame totals.
struct PassSamples {
    std::vector<std::string> order;
    std::map<std::string, std::vector<double>> ms;
    void add(const core::FrameImage& f, bool first) {
        if (first)
            for (const auto& p : f.passes) order.push_back(p.name);
        for (const auto& p : f.passes) ms[p.name].push_back(p.gpuMs);
        ms["(total)"].push_back(f.gpuTotalMs);
        ms["(readback)"].push_back(f.readbackMs);
        ms["(render cpu)"].push_back(f.cpuMs);
        ms["(latency)"].push_back(f.latencyMs);
    }
};

double medianOf(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

/// The final stage through both JPEG encoders against its RGBA8 (read back with the GPU encoder
/// off): milliseconds, bytes, PSNR and SSIM. `gpuFrame`: the last frame rendered with the GPU
/// encoder (its "jpeg" pass time and readback are in it), null when it was off.
void compareEncoders(render::Renderer& renderer, const core::FrameDesc& desc,
                     const core::FrameImage* gpuFrame, int repeat) {
    core::FrameDesc one = desc;
    one.stages = {Stage::Final};
    const bool gpuOn = gpuFrame != nullptr;
    renderer.setGpuJpeg(false);
    const core::FrameImage ref = renderer.render(one);
    if (!ref.ok() || ref.stages.empty()) return;
    const auto& src = ref.stages[0];
    const auto reference = accuracy::rgb8ToImage(src.pixels(), src.width, src.height);
    auto quality = [&](const std::vector<std::uint8_t>& jpeg, double& p, double& s) {
        const auto d = codec::decodeJpeg(jpeg);
        const auto im = accuracy::rgb8ToImage(d.rgba8, d.width, d.height);
        p = accuracy::psnr(reference, im);
        s = accuracy::ssim(reference, im);
    };
    std::printf("JPEG encoders, final stage %dx%d, quality %d, chroma %s (median of %d):\n",
                src.width, src.height, desc.jpegQuality,
                std::string(core::kJpegChromaNames[std::size_t(desc.jpegChroma)]).c_str(),
                repeat);
    std::printf("  %-10s %10s %10s %10s %9s %7s\n", "encoder", "GPU ms", "CPU ms", "bytes",
                "PSNR dB", "SSIM");
    std::vector<double> cpuMs;
    std::vector<std::uint8_t> cpuJpeg;
    for (int r = 0; r < repeat; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        cpuJpeg = codec::encodeJpeg(src.pixels(), src.width, src.height, desc.jpegQuality,
                                    desc.jpegChroma);
        cpuMs.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
    }
    double p = 0, s = 0;
    quality(cpuJpeg, p, s);
    std::printf("  %-10s %10s %10.3f %10zu %9.2f %7.4f\n", "turbojpeg", "-", medianOf(cpuMs),
                cpuJpeg.size(), p, s);
    if (!renderer.setGpuJpeg(true)) {
        std::printf("  %-10s %s\n", "gpu_jpeg", renderer.info().gpuJpegNote.c_str());
        return;
    }
    std::vector<double> gpuMs, wrapMs;
    std::vector<std::uint8_t> gpuJpeg;
    for (int r = 0; r < repeat; ++r) {
        const auto f = renderer.render(one);
        if (!f.ok() || f.stages.empty() || f.stages[0].jpeg.empty()) return;
        for (const auto& pass : f.passes)
            if (pass.name == "jpeg") gpuMs.push_back(pass.gpuMs);
        wrapMs.push_back(f.readbackMs);
        gpuJpeg = f.stages[0].jpeg;
    }
    quality(gpuJpeg, p, s);
    std::printf(
        "  %-10s %10.3f %10.3f %10zu %9.2f %7.4f   (CPU: bytes out of the mapped buffer + "
        "header)\n",
        "gpu_jpeg", medianOf(gpuMs), medianOf(wrapMs), gpuJpeg.size(), p, s);
    renderer.setGpuJpeg(gpuOn);
}

struct RenderArgs {
    core::FrameDesc desc;
    render::RendererOptions opts;
    std::string output, sheet, autoTable = core::defaultAutoQualityPath(core::dataDir());
    int repeat = 1;
    bool gpuEncoder = false, encoderAsked = false, autoQuality = false;
    core::Camera cam;
    bool haveCam = false;
    std::vector<std::string> stages;
};

int runRender(RenderArgs& a);

}  // namespace

Command addRenderCommand(CLI::App& root) {
    auto args = std::make_shared<RenderArgs>();
    RenderArgs& a = *args;
    CLI::App* app = root.add_subcommand("render", "render frames to PNG/JPEG/EXR");
    app->add_option("--scene", a.opts.scenePath,
                    "glTF 2.0 scene (default: the built-in dragon scene)");
    addSizeOption(*app, a.desc, "image size");
    addCameraOptions(*app, a.cam, a.haveCam);
    const auto flag = [](const core::FieldRange& f) { return std::string(f.flag); };
    using namespace core::field;
    app->add_option("--stage", a.stages, "stages to output, or 'all'; see --list-stages")
        ->default_str([&a] {
            std::vector<std::string> names;
            for (auto s : a.desc.stages) names.emplace_back(core::stageName(s));
            return joined(names);
        }())
        ->delimiter(',')
        ->type_name("NAME[,NAME..]");
    app->add_option("-o,--output", a.output,
                    ".png, .jpg or .exr (EXR keeps the raw float data); with several stages, "
                    "_<stage> is inserted before the extension");
    app->add_option("--contact-sheet", a.sheet, "all ten stages tiled 5x2 into one PNG/JPEG");
    app->add_option("--sky", a.desc.sky, "environment (an EXR in the asset folder's skies/)");
    app->add_option(flag(kExposure), a.desc.exposure, fieldHelp(kExposure))->capture_default_str();
    addVec3Option(*app, "--light-dir", a.desc.light.direction, "direction the sun's light travels");
    addVec3Option(*app, flag(kLightColor), a.desc.light.color, fieldHelp(kLightColor));
    app->add_option(flag(kLightIntensity), a.desc.light.intensity, fieldHelp(kLightIntensity))
        ->capture_default_str();
    app->add_option(flag(kPointLightCount), a.desc.pointLights.count, fieldHelp(kPointLightCount))
        ->capture_default_str();
    addQualityOptions(*app, a.desc.quality);
    app->add_option(flag(kJpegQuality), a.desc.jpegQuality, fieldHelp(kJpegQuality))
        ->capture_default_str();
    addJpegChromaOption(*app, a.desc.jpegChroma);
    app->add_option_function<std::string>(
           "--encoder",
           [&a](const std::string& v) {
               a.gpuEncoder = v == "gpu";
               a.encoderAsked = true;
           },
           "JPEG encoder of the final stage: the GL compute encoder (only the JPEG bytes are "
           "read back) or TurboJPEG on the CPU; also prints both encoders' ms, "
           "bytes, PSNR and SSIM against the RGBA8 frame")
        ->default_str(a.gpuEncoder ? "gpu" : "cpu")
        ->check(CLI::IsMember({"gpu", "cpu"}));
    app->add_option_function<std::string>(
           "--quality", [&a](const std::string&) { a.autoQuality = true; },
           "quality=auto: the knobs and JPEG quality `bodhi quality` chose for the scene (by "
           "name: 'default', or the --scene file's stem); overrides the knob flags")
        ->check(CLI::IsMember({"auto"}));
    app->add_option("--auto-quality", a.autoTable,
                    "the quality=auto table (default: the compiled-in accuracy/auto_default.json)");
    app->add_option("--repeat", a.repeat, "render N times and report the median GPU time per pass")
        ->check(CLI::Range(1, 10000));
    app->add_option("--gpu", a.opts.gpuIndex,
                    "EGL device index (default: first hardware device, else software)")
        ->check(CLI::Range(0, 64));
    app->add_flag_callback(
        "--list-stages",
        [] {
            for (std::size_t s = 0; s < core::kStageCount; ++s)
                std::printf("%-15s %s\n", std::string(core::kStageNames[s]).c_str(),
                            std::string(core::kStageDescriptions[s]).c_str());
            throw CLI::Success();
        },
        "print the stage names and what each shows");
    addSceneLimitOptions(*app, a.opts.sceneLimits);
    app->footer(environmentHelp());
    return {app, [args] { return runRender(*args); }};
}

namespace {

std::vector<Stage> stagesNamed(const std::vector<std::string>& names) {
    std::vector<Stage> out;
    for (const auto& n : names) {
        if (n == "all") {
            out.clear();
            for (std::size_t s = 0; s < core::kStageCount; ++s) out.push_back(Stage(s));
            break;
        }
        auto s = core::stageFromName(n);
        if (!s) throw UsageError("unknown stage '" + n + "' (see --list-stages)");
        out.push_back(*s);
    }
    return out;
}

/// --quality auto: the table's knobs for the scene (a --scene file by its stem) and size.
void applyAutoQuality(RenderArgs& a) {
    core::FrameDesc& desc = a.desc;
    core::FrameDesc probe = desc;
    if (!a.opts.scenePath.empty())
        probe.scene = std::filesystem::path(a.opts.scenePath).stem().string();
    std::string note, measured;
    try {
        const auto table = protocol::loadAutoQualityTable(a.autoTable);
        if (!table.loaded()) throw std::runtime_error(table.error());
        measured = core::measuredSize(*table.apply(probe));  // the frame's size decides
        note = table.fallbackNote(probe.scene);
    } catch (const std::exception& e) {
        throw UsageError(std::string("--quality auto: ") + e.what());
    }
    desc.quality = probe.quality;
    desc.jpegQuality = probe.jpegQuality;
    // Same rule as the server: a scene without its own entry gets the default scene's.
    if (!note.empty()) std::fprintf(stderr, "bodhi render: quality=auto: %s\n", note.c_str());
    std::printf("quality=auto (%s, scene %s, measured at %s): %s\n", a.autoTable.c_str(),
                probe.scene.c_str(), measured.c_str(), core::describeQuality(desc).c_str());
}

/// The desc the flags describe, checked.
void prepareDesc(RenderArgs& a) {
    core::FrameDesc& desc = a.desc;
    const std::string &output = a.output, &sheet = a.sheet;
    desc.autoQuality = a.autoQuality;
    if (!a.stages.empty()) desc.stages = stagesNamed(a.stages);
    if (!output.empty() && extension(output) != "png" && extension(output) != "jpg" &&
        extension(output) != "jpeg" && extension(output) != "exr")
        throw UsageError("-o must end in .png, .jpg or .exr");
    if (!sheet.empty() && extension(sheet) == "exr")
        throw UsageError("--contact-sheet writes PNG or JPEG");
    if (a.haveCam) desc.camera = a.cam;
    validateDesc(desc);
    if (desc.autoQuality) applyAutoQuality(a);
    if (!sheet.empty()) {
        desc.stages.clear();
        for (std::size_t s = 0; s < core::kStageCount; ++s) desc.stages.push_back(Stage(s));
    }
    if (extension(output) == "exr") desc.format = core::ImageFormat::Exr;
    if (extension(output) == "png" || !sheet.empty()) desc.format = core::ImageFormat::Png;
}

/// Each stage of `frame` tiled 5x2 into one picture.
core::StageImage contactSheet(const core::FrameImage& frame, int w, int h) {
    const int cols = 5, rows = 2;
    core::StageImage all;
    all.width = w * cols;
    all.height = h * rows;
    all.rgba8.assign(std::size_t(all.width) * all.height * 4, 0);
    for (std::size_t i = 0; i < frame.stages.size(); ++i) {
        int ox = int(i % cols) * w, oy = int(i / cols) * h;
        for (int y = 0; y < h; ++y)
            std::copy_n(&frame.stages[i].pixels()[std::size_t(y) * w * 4], w * 4,
                        &all.rgba8[(std::size_t(oy + y) * all.width + ox) * 4]);
    }
    return all;
}

/// The files -o and --contact-sheet name, encoded from `frame` (not yet written).
std::vector<OutputFile> encodeOutputs(const RenderArgs& a, const core::FrameImage& frame) {
    std::vector<OutputFile> files;
    const core::Encoding enc = core::encodingOf(a.desc);
    for (const auto& img : frame.stages) {
        if (a.output.empty()) break;
        std::string path =
            withStage(a.output, img.stage, frame.stages.size() > 1 && a.sheet.empty());
        files.push_back({path, "(" + std::string(core::stageName(img.stage)) + ")",
                         encodeFile(path, img, enc)});
    }
    if (!a.sheet.empty())
        files.push_back(
            {a.sheet,
             "(contact sheet: depth normals shadow_moments shadow diffuse / specular "
             "reflection composite ssao final)",
             encodeFile(a.sheet, contactSheet(frame, a.desc.width, a.desc.height), enc)});
    return files;
}

void printPasses(const render::Renderer& renderer, const core::FrameDesc& desc,
                 const core::FrameImage& frame, const PassSamples& samples, int repeat) {
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    // The rasteriser this frame used (the renderer's start-up line says what auto means here).
    const std::string raster = desc.quality.raster == core::Raster::Auto
                                   ? renderer.info().rasterAuto + " (auto)"
                                   : std::string(protocol::rasterName(desc.quality.raster));
    std::printf("%dx%d, %s passes, %s raster, %llu triangles drawn, median of %d frame(s):\n",
                desc.width, desc.height, desc.quality.computePasses ? "compute" : "fragment",
                raster.c_str(), static_cast<unsigned long long>(frame.triangles), repeat);
    std::printf("  %-16s %9s\n", "pass", "GPU ms");
    std::vector<std::string> order = samples.order;
    order.push_back("(total)");
    order.push_back("(readback)");    // render-thread ms copying out of mapped buffers
    order.push_back("(render cpu)");  // render-thread ms: recording + completing the frame
    order.push_back("(latency)");     // wall ms from submit until the frame is back
    for (auto& n : order) {
        const auto& v = samples.ms.at(n);
        std::size_t ran = v.size();
        std::printf(
            "  %-16s %9.3f%s\n", n.c_str(), median(v),
            ran < std::size_t(repeat) && n[0] != '('
                ? ("   (ran in " + std::to_string(ran) + " of " + std::to_string(repeat) +
                   (n == "sky_visibility" ? " frames: drawn once per scene, then reused)"
                                          : " frames: reused while the light is unchanged)"))
                      .c_str()
                : "");
    }
}

int runRender(RenderArgs& a) {
    prepareDesc(a);
    core::FrameDesc& desc = a.desc;
    render::Renderer renderer(a.opts);
    renderer.setLendPixels(true);  // as `bodhi serve` does: (render cpu) is what a server pays
    if (a.gpuEncoder && !renderer.setGpuJpeg(true)) {
        std::fprintf(stderr, "bodhi render: --encoder gpu: %s\n",
                     renderer.info().gpuJpegNote.c_str());
        return 1;
    }
    core::FrameImage frame;
    PassSamples samples;
    std::vector<OutputFile> files;
    // Temporal frames accumulate into one history: --repeat N at rest converges a still over N
    // jittered frames (the last is written).
    if (desc.quality.temporal == core::Temporal::Taa) desc.historyId = 1;
    for (int r = 0; r < a.repeat; ++r) {
        // The server's frame job: rendered, then the last frame's outputs encoded.
        std::string error;
        server::FrameJob job;
        job.desc = desc;
        job.encode = [&](std::shared_ptr<core::FrameImage> image) {
            try {
                if (r + 1 == a.repeat) files = encodeOutputs(a, *image);
            } catch (const std::exception& e) {
                error = e.what();
            }
            frame = std::move(*image);
        };
        job.fail = [&](std::shared_ptr<core::FrameImage>, const server::ApiError& e) {
            error = e.what();
        };
        server::runFrameJobNow(renderer, std::move(job));
        if (!error.empty()) {
            std::fprintf(stderr, "bodhi render: %s\n", error.c_str());
            return 1;
        }
        samples.add(frame, r == 0);
    }
    printPasses(renderer, desc, frame, samples, a.repeat);
    if (a.encoderAsked && desc.format == core::ImageFormat::Jpeg &&
        std::find(desc.stages.begin(), desc.stages.end(), Stage::Final) != desc.stages.end())
        compareEncoders(renderer, desc, a.gpuEncoder ? &frame : nullptr, a.repeat);
    for (const auto& f : files) {
        codec::writeFile(f.path, f.bytes);
        std::printf("wrote %s %s\n", f.path.c_str(), f.what.c_str());
    }
    return 0;
}

}  // namespace
}  // namespace bodhi::app
