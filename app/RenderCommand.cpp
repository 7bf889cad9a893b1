#include "app/RenderCommand.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "codec/ImageCodec.h"
#include "accuracy/Metrics.h"
#include "protocol/AutoQualityTable.h"
#include "renderer/Renderer.h"

namespace bodhi::app {
namespace {
using protocol::Stage;

struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

const char* kUsage = R"(usage: bodhi render [options]
  --scene PATH            glTF 2.0 scene (default: the built-in dragon scene)
  --size WxH              image size (default 1280x720)
  --eye x,y,z --target x,y,z --up x,y,z --fov DEG --near N --far F
                          camera (default: framing the model)
  --stage NAME[,NAME..]   stages to output, or 'all' (default final); see --list-stages
  -o, --output FILE       .png, .jpg or .exr (EXR keeps the raw float data); with several
                          stages, _<stage> is inserted before the extension
  --contact-sheet FILE    all ten stages tiled 5x2 into one PNG/JPEG
  --sky NAME              environment (an EXR in the asset folder's skies/)
  --exposure X            linear exposure (default 1)
  --light-dir x,y,z --light-color r,g,b --light-intensity X
  --point-lights N        number of point lights (default 12)
  --shadow-map-size N --poisson-taps N --bleed X --ssao-samples N --ssao-radius X
  --ssao-blur-taps N --no-edge-blur --no-parallax
  --ssao-method crytek|gtao
  --fragment              run screen passes as fragment shaders instead of compute
  --lod-pixels X          level of detail: target triangle area in pixels (default 0 = full)
  --raster auto|compute|hardware
                          who rasterises the G-buffer and shadow map (auto: compute where
                          the GPU has 64-bit atomics, else the raster units)
  --jpeg-quality Q        1..100 (default 90)
  --encoder gpu|cpu       JPEG encoder of the final stage: the GL compute encoder (only the
                          JPEG bytes are read back) or TurboJPEG on the CPU (default cpu); also
                          prints both encoders' ms, bytes, PSNR and SSIM against the RGBA8 frame
  --quality auto          quality=auto: the knobs and JPEG quality `bodhi quality` chose for the
                          scene (by name: 'default', or the --scene file's stem); overrides the
                          knob flags above
  --auto-quality FILE     its table (default: the compiled-in accuracy/auto_default.json)
  --repeat N              render N times and report the median GPU time per pass
  --gpu N                 EGL device index (default: first hardware device, else software)
  --list-stages           print the stage names and what each shows
 what a scene file may cost (the loader refuses past these):
)";

std::string usage() { return kUsage + protocol::sceneLimitsHelp(); }

std::vector<float> parseFloats(const std::string& flag, const std::string& v, std::size_t n) {
    std::vector<float> out;
    std::size_t pos = 0;
    while (pos <= v.size()) {
        std::size_t comma = v.find(',', pos);
        std::string part = v.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        char* end = nullptr;
        float f = std::strtof(part.c_str(), &end);
        if (part.empty() || *end != '\0' || !std::isfinite(f)) throw UsageError(flag + ": '" + v + "' is not a number list");
        out.push_back(f);
        if (comma == std::string::npos) break;
        pos = comma + 1;
    }
    if (out.size() != n) throw UsageError(flag + " takes " + std::to_string(n) + " comma-separated numbers");
    return out;
}

protocol::Vec3 vec3(const std::string& flag, const std::string& v) {
    auto f = parseFloats(flag, v, 3);
    return {f[0], f[1], f[2]};
}

int parseInt(const std::string& flag, const std::string& v, int lo, int hi) {
    char* end = nullptr;
    long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || x < lo || x > hi)
        throw UsageError(flag + " takes an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(x);
}

float parseFloat(const std::string& flag, const std::string& v, float lo, float hi) {
    float f = parseFloats(flag, v, 1)[0];
    if (f < lo || f > hi) throw UsageError(flag + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return f;
}

std::string withStage(const std::string& path, Stage s, bool several) {
    if (!several) return path;
    auto dot = path.rfind('.');
    return path.substr(0, dot) + "_" + std::string(protocol::stageName(s)) + path.substr(dot);
}

std::string extension(const std::string& path) {
    auto dot = path.rfind('.');
    std::string e = dot == std::string::npos ? "" : path.substr(dot + 1);
    std::transform(e.begin(), e.end(), e.begin(), ::tolower);
    return e;
}

void writeImage(const std::string& path, const protocol::StageImage& img, int jpegQuality) {
    std::string e = extension(path);
    std::vector<std::uint8_t> bytes;
    if ((e == "jpg" || e == "jpeg") && !img.jpeg.empty()) bytes = img.jpeg;  // the GPU's file
    else if (e == "png") bytes = codec::encodePng(img.rgba8, img.width, img.height);
    else if (e == "jpg" || e == "jpeg") bytes = codec::encodeJpeg(img.rgba8, img.width, img.height, jpegQuality);
    else bytes = codec::encodeExr(img.rgba32f, img.rawWidth, img.rawHeight);
    codec::writeFile(path, bytes);
}

accuracy::Image toImage(std::span<const std::uint8_t> rgba, int w, int h) {
    accuracy::Image im(w, h, 3);
    for (std::size_t i = 0, n = std::size_t(w) * h; i < n; ++i)
        for (int c = 0; c < 3; ++c) im.data[i * 3 + c] = rgba[i * 4 + c] / 255.0f;
    return im;
}

double medianOf(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

/// The final stage through both JPEG encoders against its RGBA8 (read back with the GPU encoder
/// off): milliseconds, bytes, PSNR and SSIM. `gpuFrame`: the last frame rendered with the GPU
/// encoder (its "jpeg" pass time and readback are in it), null when it was off.
void compareEncoders(render::Renderer& renderer, const protocol::FrameDesc& desc,
                     const protocol::FrameImage* gpuFrame, int repeat) {
    protocol::FrameDesc one = desc;
    one.stages = {Stage::Final};
    const bool gpuOn = gpuFrame != nullptr;
    renderer.setGpuJpeg(false);
    const protocol::FrameImage ref = renderer.render(one);
    if (!ref.ok() || ref.stages.empty()) return;
    const auto& src = ref.stages[0];
    const auto reference = toImage(src.rgba8, src.width, src.height);
    auto quality = [&](const std::vector<std::uint8_t>& jpeg, double& p, double& s) {
        const auto d = codec::decodeJpeg(jpeg);
        const auto im = toImage(d.rgba8, d.width, d.height);
        p = accuracy::psnr(reference, im);
        s = accuracy::ssim(reference, im);
    };
    std::printf("JPEG encoders, final stage %dx%d, quality %d (median of %d):\n", src.width,
                src.height, desc.jpegQuality, repeat);
    std::printf("  %-10s %10s %10s %10s %9s %7s\n", "encoder", "GPU ms", "CPU ms", "bytes",
                "PSNR dB", "SSIM");
    std::vector<double> cpuMs;
    std::vector<std::uint8_t> cpuJpeg;
    for (int r = 0; r < repeat; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        cpuJpeg = codec::encodeJpeg(src.rgba8, src.width, src.height, desc.jpegQuality);
        cpuMs.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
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
    std::printf("  %-10s %10.3f %10.3f %10zu %9.2f %7.4f   (CPU: bytes out of the mapped buffer + header)\n",
                "gpu_jpeg", medianOf(gpuMs), medianOf(wrapMs), gpuJpeg.size(), p, s);
    renderer.setGpuJpeg(gpuOn);
}

}  // namespace

int renderCommand(int argc, char** argv) {
    protocol::FrameDesc desc;
    desc.jpegQuality = 90;
    render::RendererOptions opts;
    std::string output, sheet;
    int repeat = 1;
    bool gpuEncoder = false, encoderAsked = false;
    std::string autoTable = protocol::defaultAutoQualityPath();
    protocol::Camera cam;
    bool haveCam = false;
    try {
        std::vector<std::string> args(argv + 1, argv + argc);
        for (std::size_t i = 0; i < args.size(); ++i) {
            const std::string& a = args[i];
            auto val = [&]() -> const std::string& {
                if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
                return args[++i];
            };
            if (a == "--help" || a == "-h") {
                std::fputs(usage().c_str(), stdout);
                return 0;
            } else if (a == "--list-stages") {
                for (std::size_t s = 0; s < protocol::kStageCount; ++s)
                    std::printf("%-15s %s\n", std::string(protocol::kStageNames[s]).c_str(),
                                std::string(protocol::kStageDescriptions[s]).c_str());
                return 0;
            } else if (a == "--scene") opts.scenePath = val();
            else if (a == "--size") {
                const std::string& v = val();
                auto x = v.find('x');
                if (x == std::string::npos) throw UsageError("--size takes WxH, e.g. 1920x1080");
                desc.width = parseInt("--size", v.substr(0, x), 16, protocol::kMaxImageSide);
                desc.height = parseInt("--size", v.substr(x + 1), 16, protocol::kMaxImageSide);
            } else if (a == "--eye") cam.eye = vec3(a, val()), haveCam = true;
            else if (a == "--target") cam.target = vec3(a, val()), haveCam = true;
            else if (a == "--up") cam.up = vec3(a, val()), haveCam = true;
            else if (a == "--fov") cam.fovDeg = parseFloat(a, val(), 1.5f, 169.0f), haveCam = true;
            else if (a == "--near") cam.nearPlane = parseFloat(a, val(), 1e-5f, 1e6f), haveCam = true;
            else if (a == "--far") cam.farPlane = parseFloat(a, val(), 1e-4f, 1e9f), haveCam = true;
            else if (a == "--stage") {
                desc.stages.clear();
                std::string v = val();
                if (v == "all") {
                    for (std::size_t s = 0; s < protocol::kStageCount; ++s) desc.stages.push_back(Stage(s));
                    continue;
                }
                std::size_t pos = 0;
                while (pos <= v.size()) {
                    auto c = v.find(',', pos);
                    std::string n = v.substr(pos, c == std::string::npos ? std::string::npos : c - pos);
                    auto s = protocol::stageFromName(n);
                    if (!s) throw UsageError("unknown stage '" + n + "' (see --list-stages)");
                    desc.stages.push_back(*s);
                    if (c == std::string::npos) break;
                    pos = c + 1;
                }
            } else if (a == "-o" || a == "--output") output = val();
            else if (a == "--contact-sheet") sheet = val();
            else if (a == "--sky") desc.sky = val();
            else if (a == "--exposure") desc.exposure = parseFloat(a, val(), 1e-4f, 1000.0f);
            else if (a == "--light-dir") desc.light.direction = vec3(a, val());
            else if (a == "--light-color") desc.light.color = vec3(a, val());
            else if (a == "--light-intensity") desc.light.intensity = parseFloat(a, val(), 0.0f, 1000.0f);
            else if (a == "--point-lights") desc.pointLights.count = parseInt(a, val(), 0, protocol::kMaxPointLights);
            else if (a == "--shadow-map-size") desc.quality.shadowMapSize = parseInt(a, val(), 64, 8192);
            else if (a == "--poisson-taps") desc.quality.poissonTaps = parseInt(a, val(), 1, 32);
            else if (a == "--bleed") desc.quality.bleedReduction = parseFloat(a, val(), 0.0f, 0.99f);
            else if (a == "--ssao-samples") desc.quality.ssaoSamples = parseInt(a, val(), 1, 64);
            else if (a == "--ssao-radius") desc.quality.ssaoRadius = parseFloat(a, val(), 1e-4f, 10.0f);
            else if (a == "--ssao-blur-taps") desc.quality.ssaoBlurTaps = parseInt(a, val(), 0, 64);
            else if (a == "--ssao-method") {
                int m = protocol::enumIndex(protocol::kSsaoMethodNames, val());
                if (m < 0) throw UsageError("--ssao-method takes crytek or gtao");
                desc.quality.ssaoMethod = protocol::SsaoMethod(m);
            } else if (a == "--no-edge-blur") desc.quality.edgeBlur = false;
            else if (a == "--no-parallax") desc.quality.parallax = false;
            else if (a == "--fragment") desc.quality.computePasses = false;
            else if (a == "--lod-pixels") desc.quality.lodPixels = parseFloat(a, val(), 0.0f, 64.0f);
            else if (a == "--raster") {
                std::string r = val();
                if (r == "auto") desc.quality.raster = protocol::Raster::Auto;
                else if (r == "compute") desc.quality.raster = protocol::Raster::Compute;
                else if (r == "hardware") desc.quality.raster = protocol::Raster::Hardware;
                else throw UsageError("--raster takes auto, compute or hardware");
            }
            else if (a == "--jpeg-quality") desc.jpegQuality = parseInt(a, val(), 1, 100);
            else if (a == "--quality") {
                if (val() != "auto") throw UsageError("--quality takes 'auto'");
                desc.autoQuality = true;
            } else if (a == "--auto-quality") autoTable = val();
            else if (a == "--repeat") repeat = parseInt(a, val(), 1, 10000);
            else if (a == "--encoder") {
                const std::string& v = val();
                if (v != "gpu" && v != "cpu") throw UsageError("--encoder takes gpu or cpu");
                gpuEncoder = v == "gpu";
                encoderAsked = true;
            }
            else if (a == "--gpu") opts.gpuIndex = parseInt(a, val(), 0, 64);
            else if (const auto* limit = protocol::findSceneLimitFlag(a)) {
                if (!protocol::setSceneLimit(opts.sceneLimits, *limit, val()))
                    throw UsageError(a + " takes a whole number from 1 to 2^62");
            } else throw UsageError("unknown option '" + a + "'");
        }
        if (!output.empty() && extension(output) != "png" && extension(output) != "jpg" &&
            extension(output) != "jpeg" && extension(output) != "exr")
            throw UsageError("-o must end in .png, .jpg or .exr");
        if (!sheet.empty() && extension(sheet) == "exr") throw UsageError("--contact-sheet writes PNG or JPEG");
        if (haveCam && !(cam.farPlane > cam.nearPlane)) throw UsageError("--far must be greater than --near");
    } catch (const UsageError& e) {
        std::fprintf(stderr, "bodhi render: %s\n%s", e.what(), usage().c_str());
        return 2;
    }
    if (haveCam) desc.camera = cam;
    if (desc.autoQuality) {
        // The table is keyed by scene name; a --scene file is looked up by its stem.
        protocol::FrameDesc probe = desc;
        if (!opts.scenePath.empty())
            probe.scene = std::filesystem::path(opts.scenePath).stem().string();
        std::string note;
        try {
            const auto table = protocol::AutoQualityTable::load(autoTable);
            if (!table.loaded()) throw std::runtime_error(table.error());
            table.apply(probe);
            note = table.fallbackNote(probe.scene);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "bodhi render: --quality auto: %s\n", e.what());
            return 2;
        }
        desc.quality = probe.quality;
        desc.jpegQuality = probe.jpegQuality;
        // Same rule as the server: a scene without its own entry gets the default scene's.
        if (!note.empty()) std::fprintf(stderr, "bodhi render: quality=auto: %s\n", note.c_str());
        std::printf("quality=auto (%s, scene %s): %s\n", autoTable.c_str(), probe.scene.c_str(),
                    protocol::describeQuality(desc).c_str());
    }
    if (!sheet.empty()) {
        desc.stages.clear();
        for (std::size_t s = 0; s < protocol::kStageCount; ++s) desc.stages.push_back(Stage(s));
    }
    if (extension(output) == "exr") desc.format = protocol::ImageFormat::Exr;
    if (extension(output) == "png" || !sheet.empty()) desc.format = protocol::ImageFormat::Png;

    try {
        render::Renderer renderer(opts);
        if (gpuEncoder && !renderer.setGpuJpeg(true)) {
            std::fprintf(stderr, "bodhi render: --encoder gpu: %s\n", renderer.info().gpuJpegNote.c_str());
            return 1;
        }
        protocol::FrameImage frame;
        std::map<std::string, std::vector<double>> samples;
        std::vector<std::string> order;
        for (int r = 0; r < repeat; ++r) {
            frame = renderer.render(desc);
            if (!frame.ok()) {
                std::fprintf(stderr, "bodhi render: %s\n", frame.error.c_str());
                return 1;
            }
            if (r == 0)
                for (auto& p : frame.passes) order.push_back(p.name);
            for (auto& p : frame.passes) samples[p.name].push_back(p.gpuMs);
            samples["(total)"].push_back(frame.gpuTotalMs);
            samples["(readback)"].push_back(frame.readbackMs);
            samples["(render cpu)"].push_back(frame.cpuMs);
            samples["(latency)"].push_back(frame.latencyMs);
        }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v[v.size() / 2];
        };
        std::printf("%dx%d, %s passes, %llu triangles drawn, median of %d frame(s):\n", desc.width,
                    desc.height, desc.quality.computePasses ? "compute" : "fragment",
                    static_cast<unsigned long long>(frame.triangles), repeat);
        std::printf("  %-16s %9s\n", "pass", "GPU ms");
        order.push_back("(total)");
        order.push_back("(readback)");    // render-thread ms copying out of mapped buffers
        order.push_back("(render cpu)");  // render-thread ms: recording + completing the frame
        order.push_back("(latency)");     // wall ms from submit until the frame is back
        for (auto& n : order) {
            std::size_t ran = samples[n].size();
            std::printf("  %-16s %9.3f%s\n", n.c_str(), median(samples[n]),
                        ran < std::size_t(repeat) && n[0] != '('
                            ? ("   (ran in " + std::to_string(ran) + " of " + std::to_string(repeat) +
                               " frames: reused while the light is unchanged)").c_str()
                            : "");
        }
        if (encoderAsked && desc.format == protocol::ImageFormat::Jpeg &&
            std::find(desc.stages.begin(), desc.stages.end(), Stage::Final) != desc.stages.end())
            compareEncoders(renderer, desc, gpuEncoder ? &frame : nullptr, repeat);
        for (const auto& img : frame.stages) {
            if (output.empty()) break;
            std::string path = withStage(output, img.stage, frame.stages.size() > 1 && sheet.empty());
            writeImage(path, img, desc.jpegQuality);
            std::printf("wrote %s (%s)\n", path.c_str(), std::string(protocol::stageName(img.stage)).c_str());
        }
        if (!sheet.empty()) {
            const int cols = 5, rows = 2, w = desc.width, h = desc.height;
            protocol::StageImage all;
            all.width = w * cols;
            all.height = h * rows;
            all.rgba8.assign(std::size_t(all.width) * all.height * 4, 0);
            for (std::size_t i = 0; i < frame.stages.size(); ++i) {
                int ox = int(i % cols) * w, oy = int(i / cols) * h;
                for (int y = 0; y < h; ++y)
                    std::copy_n(&frame.stages[i].rgba8[std::size_t(y) * w * 4], w * 4,
                                &all.rgba8[(std::size_t(oy + y) * all.width + ox) * 4]);
            }
            writeImage(sheet, all, desc.jpegQuality);
            std::printf("wrote %s (contact sheet: depth normals shadow_moments shadow diffuse / specular "
                        "reflection composite ssao final)\n", sheet.c_str());
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bodhi render: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace bodhi::app
