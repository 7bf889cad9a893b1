// bodhi bench: the same scripted frames through the seed-style baseline and the default fast
// path, in one process on one GPU, so the two are compared as a ratio taken in one run.
//
//   baseline: hardware raster G-buffer and shadow map every frame, fragment-shader screen passes,
//             synchronous readback, JPEG on one core;
//   fast:     the defaults (quality.raster=auto, compute screen passes, shadow moments reused
//             while the light holds still).
// Two scenarios per scene and size: an orbiting camera under a fixed light, and the light moving
// every frame. Per pass: GPU ms (timer queries) median and p95; readback, encode, frame-to-JPEG.
#include "app/BenchCommand.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/Paths.h"
#include "renderer/Renderer.h"
#include "server/FrameEncoder.h"
#include "server/FrameJob.h"

namespace bodhi::app {
namespace {

struct Stats {
    double median = 0, p95 = 0;
    std::size_t n = 0;
};

Stats stats(std::vector<double> v) {
    Stats s;
    s.n = v.size();
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    s.median = v[v.size() / 2];
    s.p95 = v[std::min(v.size() - 1, std::size_t(std::ceil(0.95 * double(v.size()))) - 1)];
    return s;
}

enum class Path { Baseline, Fast };
const char* pathName(Path p) {
    return p == Path::Baseline ? "baseline" : "fast";
}

struct Run {
    std::string scene, scenario;
    int width = 0, height = 0;
    Path path = Path::Fast;
    std::vector<std::string> passOrder;
    std::map<std::string, std::vector<double>> passMs;  // only frames where the pass ran
    std::vector<double> gpu, readback, encode, frameToJpeg;
    std::size_t jpegBytes = 0;
    std::string encoder;          ///< "gpu" (the renderer's compute encoder) or "cpu" (TurboJPEG)
    std::uint64_t triangles = 0;  // drawn in the last frame (levels of detail applied)
    int frames = 0;
};

// The camera on a circle around the framing camera's target, at its distance and height.
core::Camera orbit(const core::Camera& base, int i, int n) {
    core::Camera c = base;
    float dx = base.eye[0] - base.target[0], dz = base.eye[2] - base.target[2];
    float r = std::sqrt(dx * dx + dz * dz), a0 = std::atan2(dz, dx);
    float a = a0 + 6.2831853f * float(i) / float(std::max(n, 1)) * 0.25f;  // a quarter turn
    c.eye = {base.target[0] + r * std::cos(a), base.eye[1], base.target[2] + r * std::sin(a)};
    return c;
}

core::Vec3 sweepLight(const core::Vec3& base, int i) {
    float a = 0.05f * float(i + 1);  // a new direction every frame
    float ca = std::cos(a), sa = std::sin(a);
    return {base[0] * ca - base[2] * sa, base[1], base[0] * sa + base[2] * ca};
}

struct EncodedFrame {
    core::FrameImage frame;
    std::size_t bytes = 0;  ///< of the first stage's file
    std::chrono::steady_clock::time_point encodeStart, encodeEnd;
    std::string error;
};

/// One frame through the server's frame job: rendered, then its first stage encoded as the
/// server encodes it (the GPU's JPEG as it is, else TurboJPEG on this thread).
EncodedFrame renderEncoded(render::Renderer& r, const core::FrameDesc& d) {
    EncodedFrame out;
    server::FrameJob job;
    job.desc = d;
    job.encode = [&](std::shared_ptr<core::FrameImage> image) {
        out.encodeStart = std::chrono::steady_clock::now();
        try {
            if (image->stages.empty()) throw std::runtime_error("no stage rendered");
            server::FrameEncoder().encode(image->stages.front(), core::encodingOf(d),
                                          [&](auto bytes) { out.bytes = bytes.size(); });
        } catch (const std::exception& e) {
            out.error = e.what();
        }
        out.encodeEnd = std::chrono::steady_clock::now();
        out.frame = std::move(*image);
    };
    job.fail = [&](std::shared_ptr<core::FrameImage>, const server::ApiError& e) {
        out.error = e.what();
    };
    server::runFrameJobNow(r, std::move(job));
    return out;
}

Run runOne(render::Renderer& r, const std::string& scene, int w, int h, Path path,
           const std::string& scenario, int frames) {
    Run run;
    run.scene = scene;
    run.scenario = scenario;
    run.width = w;
    run.height = h;
    run.path = path;
    run.frames = frames;
    core::FrameDesc d;
    d.scene = scene;
    d.width = w;
    d.height = h;
    if (path == Path::Baseline) {
        d.quality.raster = core::Raster::Hardware;
        d.quality.computePasses = false;
    }
    r.setShadowCache(path == Path::Fast);
    // The fast path encodes on the GPU where the renderer can (its "jpeg" pass; the CPU then
    // only joins the intervals); the baseline encodes on one core, as the seed did.
    const bool gpuJpeg = r.setGpuJpeg(path == Path::Fast) && path == Path::Fast;
    run.encoder = gpuJpeg ? "gpu" : "cpu";
    const core::Camera base = r.framingCamera(scene);
    const core::Vec3 light0 = d.light.direction;
    constexpr int kWarm = 5;
    for (int i = -kWarm; i < frames; ++i) {
        d.camera = orbit(base, std::max(i, 0), frames);
        if (scenario == "light") d.light.direction = sweepLight(light0, i + kWarm);
        auto t0 = std::chrono::steady_clock::now();
        const EncodedFrame e = renderEncoded(r, d);
        if (!e.error.empty()) throw std::runtime_error(scene + ": " + e.error);
        const core::FrameImage& f = e.frame;
        const auto e0 = e.encodeStart, t1 = e.encodeEnd;
        if (i < 0) continue;
        if (run.passOrder.empty())
            for (const auto& p : f.passes) run.passOrder.push_back(p.name);
        for (const auto& p : f.passes) {
            if (std::find(run.passOrder.begin(), run.passOrder.end(), p.name) ==
                run.passOrder.end())
                run.passOrder.push_back(p.name);
            run.passMs[p.name].push_back(p.gpuMs);
        }
        run.gpu.push_back(f.gpuTotalMs);
        run.readback.push_back(f.readbackMs);
        run.encode.push_back(std::chrono::duration<double, std::milli>(t1 - e0).count());
        run.frameToJpeg.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        run.jpegBytes = e.bytes;
        run.triangles = f.triangles;
    }
    return run;
}

void printRun(const Run& base, const Run* fast) {
    std::printf(
        "\n%s %dx%d, %s: GPU ms median / p95 per pass (%d frames)\n", base.scene.c_str(),
        base.width, base.height,
        base.scenario == "orbit" ? "orbiting camera, fixed light" : "light moving every frame",
        base.frames);
    std::printf("  %-18s %18s %18s\n", "", "baseline", fast ? "fast" : "");
    std::vector<std::string> names = base.passOrder;
    if (fast)
        for (const auto& n : fast->passOrder)
            if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    auto cell = [](const Run* r, const std::vector<double>* v) {
        char buf[64];
        if (!r || !v || v->empty()) return std::string("-");
        Stats s = stats(*v);
        if (s.n < std::size_t(r->frames))
            std::snprintf(buf, sizeof buf, "%.3f/%.3f (%zu/%d)", s.median, s.p95, s.n, r->frames);
        else
            std::snprintf(buf, sizeof buf, "%.3f / %.3f", s.median, s.p95);
        return std::string(buf);
    };
    auto find = [](const Run* r, const std::string& n) -> const std::vector<double>* {
        if (!r) return nullptr;
        auto it = r->passMs.find(n);
        return it == r->passMs.end() ? nullptr : &it->second;
    };
    for (const auto& n : names)
        std::printf("  %-18s %18s %18s\n", n.c_str(), cell(&base, find(&base, n)).c_str(),
                    cell(fast, find(fast, n)).c_str());
    auto row = [&](const char* label, const std::vector<double>& a, const std::vector<double>* b) {
        std::printf("  %-18s %18s %18s\n", label, cell(&base, &a).c_str(), cell(fast, b).c_str());
    };
    row("(GPU total)", base.gpu, fast ? &fast->gpu : nullptr);
    row("(readback)", base.readback, fast ? &fast->readback : nullptr);
    // CPU time spent encoding (a GPU-encoded frame: joining its intervals; its GPU time is the
    // "jpeg" pass above).
    const std::string encodeLabel =
        "(encode " + base.encoder + (fast ? "/" + fast->encoder : std::string()) + ")";
    row(encodeLabel.c_str(), base.encode, fast ? &fast->encode : nullptr);
    row("(frame to JPEG)", base.frameToJpeg, fast ? &fast->frameToJpeg : nullptr);
    std::printf("  %-18s %18llu %18s\n", "(triangles drawn)",
                static_cast<unsigned long long>(base.triangles),
                fast ? std::to_string(fast->triangles).c_str() : "");
    if (fast) {
        double g = stats(base.gpu).median / std::max(stats(fast->gpu).median, 1e-9);
        double j = stats(base.frameToJpeg).median / std::max(stats(fast->frameToJpeg).median, 1e-9);
        std::printf("  baseline / fast: GPU %.1fx, frame to JPEG %.1fx\n", g, j);
    }
}

nlohmann::json toJson(const Run& r) {
    auto js = [](const std::vector<double>& v) {
        Stats s = stats(v);
        return nlohmann::json{{"median_ms", s.median}, {"p95_ms", s.p95}, {"frames", s.n}};
    };
    nlohmann::json passes = nlohmann::json::array();
    for (const auto& n : r.passOrder) passes.push_back({{"name", n}, {"gpu", js(r.passMs.at(n))}});
    return {{"scene", r.scene},
            {"scenario", r.scenario},
            {"width", r.width},
            {"height", r.height},
            {"path", pathName(r.path)},
            {"frames", r.frames},
            {"passes", passes},
            {"gpu_total", js(r.gpu)},
            {"readback", js(r.readback)},
            {"encode", js(r.encode)},
            {"frame_to_jpeg", js(r.frameToJpeg)},
            {"jpeg_bytes", r.jpegBytes},
            {"encoder", r.encoder},
            {"triangles_drawn", r.triangles}};
}

// One horizontal stacked bar per run: each pass's median GPU ms (a pass that ran in k of n
// frames counts k/n of its median), then readback and encode; one scale for every bar.
std::string chart(const std::vector<Run>& runs, const std::string& title) {
    std::vector<std::string> names;
    for (const auto& r : runs)
        for (const auto& n : r.passOrder)
            if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    names.push_back("readback");
    names.push_back("encode (CPU side)");
    static const char* kColours[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f",
                                     "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac",
                                     "#1f77b4", "#aec7e8", "#2ca02c", "#98df8a", "#d62728",
                                     "#ff9896", "#9467bd"};
    auto colour = [&](std::size_t i) { return kColours[i % (sizeof kColours / sizeof *kColours)]; };
    auto segments = [&](const Run& r) {
        std::vector<double> v(names.size(), 0.0);
        for (std::size_t i = 0; i + 2 < names.size(); ++i) {
            auto it = r.passMs.find(names[i]);
            if (it != r.passMs.end())
                v[i] = stats(it->second).median * double(it->second.size()) / std::max(r.frames, 1);
        }
        v[names.size() - 2] = stats(r.readback).median;
        v[names.size() - 1] = stats(r.encode).median;
        return v;
    };
    double maxMs = 1e-6;
    for (const auto& r : runs) {
        double t = 0;
        for (double x : segments(r)) t += x;
        maxMs = std::max(maxMs, t);
    }
    const int left = 300, width = 620, barH = 16, gap = 6, top = 40;
    const int legendTop = top + int(runs.size()) * (barH + gap) + 30;
    const int height = legendTop + int((names.size() + 3) / 4) * 18 + 20;
    std::ostringstream s;
    s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << left + width + 40 << "' height='"
      << height
      << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' "
         "fill='white'/>\n"
      << "<text x='10' y='20' font-size='14'>" << title << "</text>\n";
    for (std::size_t k = 0; k < runs.size(); ++k) {
        const Run& r = runs[k];
        int y = top + int(k) * (barH + gap);
        s << "<text x='10' y='" << y + 12 << "'>" << r.scene << " " << r.width << "x" << r.height
          << " " << r.scenario << " " << pathName(r.path) << "</text>\n";
        double x = left, total = 0;
        auto seg = segments(r);
        for (std::size_t i = 0; i < seg.size(); ++i) {
            double wpx = seg[i] / maxMs * width;
            total += seg[i];
            if (wpx > 0.05)
                s << "<rect x='" << x << "' y='" << y << "' width='" << wpx << "' height='" << barH
                  << "' fill='" << colour(i) << "'><title>" << names[i] << " " << seg[i]
                  << " ms</title></rect>\n";
            x += wpx;
        }
        s << "<text x='" << x + 4 << "' y='" << y + 12 << "'>" << std::round(total * 100) / 100
          << " ms</text>\n";
    }
    for (int t = 0; t <= 4; ++t) {
        double ms = maxMs * t / 4;
        int x = left + width * t / 4;
        s << "<line x1='" << x << "' x2='" << x << "' y1='" << top - 6 << "' y2='" << legendTop - 24
          << "' stroke='#ccc'/><text x='" << x << "' y='" << legendTop - 12
          << "' text-anchor='middle'>" << std::round(ms * 100) / 100 << " ms</text>\n";
    }
    for (std::size_t i = 0; i < names.size(); ++i) {
        int x = 10 + int(i % 4) * 230, y = legendTop + int(i / 4) * 18;
        s << "<rect x='" << x << "' y='" << y << "' width='12' height='12' fill='" << colour(i)
          << "'/><text x='" << x + 16 << "' y='" << y + 10 << "'>" << names[i] << "</text>\n";
    }
    s << "</svg>\n";
    return s.str();
}

struct BenchArgs {
    std::vector<std::pair<int, int>> sizes = {{1280, 720}, {1920, 1080}, {3840, 2160}};
    std::vector<std::string> scenes = {"default", "dragon_full"};
    std::vector<Path> paths = {Path::Baseline, Path::Fast};
    int frames = 60;
    std::string out = "bench-out";
    render::RendererOptions opts;
};

int runBench(const BenchArgs& a);

}  // namespace

Command addBenchCommand(CLI::App& root) {
    auto args = std::make_shared<BenchArgs>();
    BenchArgs& a = *args;
    a.opts.log = false;
    CLI::App* app = root.add_subcommand(
        "bench", "baseline vs fast path: per-pass GPU ms, readback, encode, JSON and SVG chart");
    addSizesOption(*app, a.sizes, "image sizes");
    app->add_option("--scenes", a.scenes,
                    "'default' and/or glTF files; 'dragon_full' is the asset folder's "
                    "full-resolution dragon (871k triangles) when set-up built it")
        ->default_str(joined(a.scenes))
        ->delimiter(',')
        ->type_name("NAME[,NAME..]");
    app->add_option("--frames", a.frames, "measured frames per run (5 more warm up first)")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    app->add_option_function<std::vector<std::string>>(
           "--paths",
           [&a](const std::vector<std::string>& v) {
               a.paths.clear();
               for (const auto& p : v)
                   a.paths.push_back(p == "baseline" ? Path::Baseline : Path::Fast);
           },
           "which paths to run")
        ->default_str([&a] {
            std::vector<std::string> names;
            for (auto p : a.paths) names.emplace_back(p == Path::Baseline ? "baseline" : "fast");
            return joined(names);
        }())
        ->delimiter(',')
        ->check(CLI::IsMember({"baseline", "fast"}))
        ->type_name("baseline,fast");
    app->add_option("--out", a.out, "writes DIR/bench.json and DIR/bench.svg")
        ->capture_default_str();
    app->add_option("--gpu", a.opts.gpuIndex,
                    "EGL device index (default: first hardware device, else software)")
        ->check(CLI::Range(0, 64));
    app->footer("Prints one table per scene, size and scenario, and the ratio baseline / fast.\n" +
                environmentHelp());
    return {app, [args] { return runBench(*args); }};
}

namespace {

int runBench(const BenchArgs& a) {
    const auto& sizes = a.sizes;
    const auto& scenes = a.scenes;
    const auto& paths = a.paths;
    const int frames = a.frames;
    const std::string& out = a.out;
    const render::RendererOptions& opts = a.opts;
    if (sizes.empty() || scenes.empty() || paths.empty()) throw UsageError("nothing to run");
    render::Renderer r(opts);
    const auto info = r.info();
    const std::string assets =
        render::resolveAssetDir(opts.assetDir, core::dataDir(opts.dataDir));
    std::vector<std::string> names;
    for (const auto& s : scenes) {
        if (s == "default") {
            names.push_back(s);
        } else if (s == "dragon_full") {
            std::string p = assets + "/dragon_full.glb";
            if (!std::filesystem::exists(p)) {
                std::printf("bench: skipping dragon_full: %s not built (tools/setup.sh assets)\n",
                            p.c_str());
                continue;
            }
            r.registerScene(s, p);
            names.push_back(s);
        } else {
            std::string n = std::filesystem::path(s).stem().string();
            r.registerScene(n, s);
            names.push_back(n);
        }
    }
    std::printf("bodhi bench on %s (%s), raster=auto is %s\n", info.glRenderer.c_str(),
                info.glVersion.c_str(), info.rasterAuto.c_str());
    std::vector<Run> runs;
    for (const auto& scene : names)
        for (auto [w, h] : sizes)
            for (const char* scenario : {"orbit", "light"}) {
                std::optional<Run> base, fast;
                for (Path p : paths) {
                    Run run = runOne(r, scene, w, h, p, scenario, frames);
                    (p == Path::Baseline ? base : fast) = run;
                    runs.push_back(std::move(run));
                }
                printRun(base ? *base : *fast, base && fast ? &*fast : nullptr);
                std::fflush(stdout);
            }
    std::filesystem::create_directories(out);
    nlohmann::json j = {{"gl_renderer", info.glRenderer},
                        {"gl_version", info.glVersion},
                        {"device", info.device},
                        {"raster_auto", info.rasterAuto},
                        {"frames", frames},
                        {"runs", nlohmann::json::array()}};
    for (const auto& run : runs) j["runs"].push_back(toJson(run));
    std::ofstream(out + "/bench.json") << j.dump(2) << "\n";
    std::ofstream(out + "/bench.svg")
        << chart(runs, "bodhi bench: median ms per frame on " + info.glRenderer);
    std::printf("\nwrote %s/bench.json and %s/bench.svg\n", out.c_str(), out.c_str());
    return 0;
}

}  // namespace
}  // namespace bodhi::app
