// `bodhi video`: what H.264 costs and keeps against JPEG on the camera orbit a user makes. Renders
// N frames of an orbit at F frames/s, each twice: lossless (the truth) and as a video frame (the
// renderer's NV12 pass, as sessions get it). Codes the NV12 frames with each preset and bitrate,
// decodes every unit, and scores it against the lossless frame; JPEG at each quality beside it.
// Given a truth of the view (`--truth`, e.g. `bodhi reference`'s path-traced PNG), the orbit ends
// at that view and the last frame of each row, as the viewer would see it, is scored against it.
#include "app/VideoCommand.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>
#include <numeric>
#include <optional>
#include <span>
#include <thread>

#include <nlohmann/json.hpp>

#include "accuracy/ImageFiles.h"
#include "accuracy/Metrics.h"
#include "codec/ImageCodec.h"
#include "codec/Video.h"
#include "codec/Yuv.h"
#include "protocol/Json.h"
#include "protocol/Stream.h"
#include "renderer/Renderer.h"

namespace bodhi::app {
namespace {

struct VideoArgs {
    core::FrameDesc desc;
    int frames = 45;
    double fps = 30.0;
    double orbitDegPerS = 45.0;
    std::vector<int> bitratesKbps = {0};
    std::vector<std::string> presets = {"superfast"};
    std::vector<std::string> x264Params = {""};  ///< each set (x264's key=value:key=value) a row
    std::vector<int> jpegQualities = {85, 50};
    int threads = 4;
    std::vector<int> crfs = {20};
    std::string json;
    std::string truth;  ///< a truth of the view the orbit ends at (PNG or JPEG); "" none
    render::RendererOptions opts;
};

struct Row {
    std::string codec, setting;
    double mbitS = 0, keyKb = 0, frameKb = 0, ssimMean = 0, ssimMin = 0, ssimY = 0, encodeMsP50 = 0,
           encodeMsMax = 0;
    double ssimTruth = -1;  ///< the last frame decoded, RGB, against the truth; -1 without one
};

/// A frame as 4:2:0 planes in [0, 1]: what video SSIM is taken on (ffmpeg's ssim filter too).
struct Planes {
    accuracy::Image y, cb, cr;
};

accuracy::Image plane(const std::uint8_t* p, int stride, int step, int w, int h) {
    accuracy::Image img(w, h, 1);
    for (int yy = 0; yy < h; ++yy)
        for (int x = 0; x < w; ++x)
            img.at(x, yy) = p[std::size_t(yy) * stride + std::size_t(x) * step] / 255.0f;
    return img;
}

/// The planes of an RGBA frame, converted as the server converts it (codec/Yuv.h).
Planes planesOfRgba(std::span<const std::uint8_t> rgba, int w, int h) {
    const auto l = codec::yuv::Nv12Layout::of(w, h);
    std::vector<std::uint8_t> nv12(l.bytes());
    codec::yuv::rgbaToNv12(rgba, l, nv12);
    const std::uint8_t* c = nv12.data() + l.lumaBytes();
    return {plane(nv12.data(), l.stride, 1, w, h), plane(c, l.stride, 2, w / 2, h / 2),
            plane(c + 1, l.stride, 2, w / 2, h / 2)};
}

Planes planesOf(const codec::video::DecodedFrame& f) {
    return {plane(f.y.data(), f.width, 1, f.width, f.height),
            plane(f.cb.data(), f.width / 2, 1, f.width / 2, f.height / 2),
            plane(f.cr.data(), f.width / 2, 1, f.width / 2, f.height / 2)};
}

struct Score {
    double all = 0, y = 0;
};

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

/// SSIM of each decoded frame against its truth, in parallel (a 1080p SSIM is ~0.1 s a core):
/// per plane, and over all three weighted by their pixels (4:1:1), as ffmpeg's ssim filter does.
std::vector<Score> ssimAll(const std::vector<Planes>& truth, const std::vector<Planes>& decoded) {
    std::vector<Score> out(truth.size());
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::future<void>> jobs;
    for (unsigned t = 0; t < threads; ++t)
        jobs.push_back(std::async(std::launch::async, [&, t] {
            for (std::size_t i = t; i < truth.size(); i += threads) {
                const double y = accuracy::ssim(truth[i].y, decoded[i].y);
                const double cb = accuracy::ssim(truth[i].cb, decoded[i].cb);
                const double cr = accuracy::ssim(truth[i].cr, decoded[i].cr);
                out[i] = {(4.0 * y + cb + cr) / 6.0, y};
            }
        }));
    for (auto& j : jobs) j.get();
    return out;
}

void finish(Row& r, const std::vector<Score>& ssim, const std::vector<double>& encodeMs,
            std::size_t bytes, std::size_t keyBytes, int frames, double fps) {
    r.mbitS = double(bytes) * 8.0 / (frames / fps) / 1e6;
    r.keyKb = keyBytes / 1e3;
    r.frameKb = double(bytes) / frames / 1e3;
    r.ssimMin = 1.0;
    for (const auto& s : ssim) {
        r.ssimMean += s.all / double(ssim.size());
        r.ssimY += s.y / double(ssim.size());
        r.ssimMin = std::min(r.ssimMin, s.all);
    }
    r.encodeMsP50 = median(encodeMs);
    r.encodeMsMax = *std::max_element(encodeMs.begin(), encodeMs.end());
}

/// The quality knobs that differ from the defaults, as the protocol writes them.
nlohmann::json knobsNotDefault(const core::Quality& q) {
    const nlohmann::json all = protocol::qualityToJson(q), defaults = protocol::qualityToJson({});
    nlohmann::json changed = nlohmann::json::object();
    for (const auto& [key, value] : all.items())
        if (!defaults.contains(key) || defaults[key] != value) changed[key] = value;
    return changed;
}

/// The orbit's frames, each rendered lossless (the truth) and as the video frame sessions code.
struct Orbit {
    std::vector<std::vector<std::uint8_t>> lossless, nv12;
    std::vector<Planes> planes;  ///< the lossless frames' 4:2:0 planes, what rows are scored on
    std::vector<double> nv12PassMs;
    int worstNv12Diff = 0;  ///< GPU against CPU conversion; -1: the renderer has no GPU pass
    std::size_t nv12Differing = 0;
    std::optional<accuracy::Image> truth;  ///< the view the orbit ends at, when one was given
    double losslessTruth = -1;             ///< the last lossless frame against it
};

/// SSIM of the last frame of a row (RGBA8, as the viewer gets it) against the truth, RGB as
/// `bodhi compare` scores it; -1 without a truth.
double truthScore(const Orbit& o, std::span<const std::uint8_t> rgba, int w, int h) {
    return o.truth ? accuracy::ssim(*o.truth, accuracy::rgb8ToImage(rgba, w, h)) : -1;
}

/// The NV12 frame `vid` carries, checked against the CPU conversion of `rgba` into `o`.
void addNv12(Orbit& o, const core::FrameImage& vid, const std::vector<std::uint8_t>& rgba,
             const codec::yuv::Nv12Layout& layout) {
    const auto gpu = vid.stages.at(0).nv12Pixels();
    std::vector<std::uint8_t> cpu(layout.bytes());
    codec::yuv::rgbaToNv12(rgba, layout, cpu);
    if (gpu.size() >= layout.bytes()) {
        for (std::size_t k = 0; k < layout.bytes(); ++k) {
            const int diff = std::abs(int(gpu[k]) - int(cpu[k]));
            o.worstNv12Diff = std::max(o.worstNv12Diff, diff);
            o.nv12Differing += diff != 0;
        }
        o.nv12.emplace_back(gpu.begin(), gpu.begin() + std::ptrdiff_t(layout.bytes()));
    } else {
        o.nv12.push_back(std::move(cpu));  // no GPU pass here: the server converts likewise
        o.worstNv12Diff = -1;
    }
    for (const auto& p : vid.passes)
        if (p.name == "nv12") o.nv12PassMs.push_back(p.gpuMs);
}

Orbit renderOrbit(VideoArgs& a, render::Renderer& r) {
    core::FrameDesc& d = a.desc;
    const core::Camera base = r.framingCamera(d.scene);
    const float dx = base.eye[0] - base.target[0], dz = base.eye[2] - base.target[2];
    const float radius = std::sqrt(dx * dx + dz * dz), a0 = std::atan2(dz, dx);
    const auto layout = codec::yuv::Nv12Layout::of(d.width, d.height);
    constexpr std::uint64_t kLosslessHistory = 1, kVideoHistory = 2;
    // The accumulation a session's video frames get (quality.temporal auto resolved as for
    // them), asked for explicitly so that the lossless frames get it too. The loop sets the
    // format and history of each render.
    d.format = core::ImageFormat::H264;
    d.historyId = kVideoHistory;
    d.quality.temporal = core::temporalOf(d);
    const bool temporal = d.quality.temporal == core::Temporal::Taa;
    Orbit o;
    if (!a.truth.empty()) {
        o.truth = accuracy::readDisplayImage(a.truth);
        if (o.truth->width != d.width || o.truth->height != d.height)
            throw UsageError("--truth: " + a.truth + " is " + std::to_string(o.truth->width) +
                             "x" + std::to_string(o.truth->height) + ", the orbit " +
                             std::to_string(d.width) + "x" + std::to_string(d.height));
    }
    // With a truth the orbit ends at its view (the framing camera), else it starts there.
    const int endFrame = o.truth ? a.frames - 1 : 0;
    for (int i = 0; i < a.frames; ++i) {
        const float angle = a0 + float(a.orbitDegPerS * 3.14159265358979 / 180.0 *
                                       double(i - endFrame) / a.fps);
        d.camera = base;
        d.camera->eye = {base.target[0] + radius * std::cos(angle), base.eye[1],
                         base.target[2] + radius * std::sin(angle)};
        // With temporal accumulation the lossless and the video frames keep a history each:
        // the same cameras and jitter sequence, so the two stay the same frame.
        d.historyReset = i == 0;
        d.format = core::ImageFormat::Png;
        d.historyId = temporal ? kLosslessHistory : 0;
        auto png = r.render(d);
        d.format = core::ImageFormat::H264;
        d.historyId = temporal ? kVideoHistory : 0;
        auto vid = r.render(d);
        if (!png.ok() || !vid.ok()) throw std::runtime_error(png.ok() ? vid.error : png.error);
        const auto px = png.stages.at(0).pixels();
        o.lossless.emplace_back(px.begin(), px.end());
        o.planes.push_back(planesOfRgba(o.lossless.back(), d.width, d.height));
        addNv12(o, vid, o.lossless.back(), layout);
    }
    o.losslessTruth = truthScore(o, o.lossless.back(), d.width, d.height);
    return o;
}

/// One libx264 setting of the table.
struct H264Setting {
    std::string preset;
    std::string params;  ///< x264 options after the preset ("" none)
    int crf = 20;
    int kbps = 0;  ///< the cap; 0: the size's default
};

/// The orbit coded with one libx264 setting, decoded and scored.
Row h264Row(const VideoArgs& a, const Orbit& o, const H264Setting& s) {
    const int w = a.desc.width, h = a.desc.height;
    codec::video::EncoderConfig cfg;
    cfg.width = w;
    cfg.height = h;
    cfg.fps = a.fps;
    cfg.bitrateKbps = s.kbps > 0 ? s.kbps : int(protocol::defaultBitrateKbps(w, h));
    cfg.preset = s.preset;
    cfg.x264Params = s.params;
    cfg.threads = a.threads;
    cfg.crf = s.crf;
    codec::video::Encoder enc(cfg);
    codec::video::Decoder dec;
    std::vector<Planes> decoded;
    std::vector<double> ms;
    std::size_t bytes = 0, keyBytes = 0;
    std::vector<std::uint8_t> last;  // the last frame decoded, RGBA
    for (int i = 0; i < a.frames; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        auto au = enc.encode(o.nv12[i], i == 0);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        bytes += au.bytes.size();
        if (i == 0) keyBytes = au.bytes.size();
        auto pic = dec.decode(au.bytes);
        if (!pic) throw std::runtime_error("unit " + std::to_string(i) + " gave no picture");
        decoded.push_back(planesOf(*pic));
        if (i + 1 == a.frames) last = std::move(pic->rgba8);
    }
    Row row;
    row.codec = "h264 " + enc.name();
    row.setting = s.preset + (s.params.empty() ? "" : " " + s.params) + " crf " +
                  std::to_string(cfg.crf) + " <= " + std::to_string(cfg.bitrateKbps) + " kbps";
    finish(row, ssimAll(o.planes, decoded), ms, bytes, keyBytes, a.frames, a.fps);
    row.ssimTruth = truthScore(o, last, w, h);
    return row;
}

/// The lossless frames as JPEG at quality `q`, decoded and scored.
Row jpegRow(const VideoArgs& a, const Orbit& o, int q) {
    const int w = a.desc.width, h = a.desc.height;
    std::vector<Planes> decoded;
    std::vector<double> ms;
    std::size_t bytes = 0;
    std::vector<std::uint8_t> last;  // the last frame decoded, RGBA
    for (int i = 0; i < a.frames; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        auto jpeg = codec::encodeJpeg(o.lossless[i], w, h, q);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        bytes += jpeg.size();
        auto rgba = codec::decodeJpeg(jpeg).rgba8;
        decoded.push_back(planesOfRgba(rgba, w, h));
        if (i + 1 == a.frames) last = std::move(rgba);
    }
    Row row;
    row.codec = "jpeg turbojpeg";
    row.setting = "q" + std::to_string(q) + " 4:2:0";
    finish(row, ssimAll(o.planes, decoded), ms, bytes, 0, a.frames, a.fps);
    row.ssimTruth = truthScore(o, last, w, h);
    return row;
}

void printTable(const VideoArgs& a, const std::string& glRenderer, const Orbit& o,
                const std::vector<Row>& rows) {
    const auto& choice = codec::video::encoderChoice();
    std::printf("bodhi video on %s: %dx%d, %d frames of a %g deg/s orbit at %g frames/s, knobs %s\n",
                glRenderer.c_str(), a.desc.width, a.desc.height, a.frames, a.orbitDegPerS, a.fps,
                knobsNotDefault(a.desc.quality).dump().c_str());
    std::printf("H.264 encoder here: %s (%s)\n", choice.name.c_str(), choice.note.c_str());
    std::printf("NV12 pass: %s GPU ms a frame (median); GPU vs CPU conversion: %s\n",
                o.nv12PassMs.empty() ? "-" : std::to_string(median(o.nv12PassMs)).c_str(),
                o.worstNv12Diff < 0 ? "no GPU pass"
                                    : ("max difference " + std::to_string(o.worstNv12Diff) +
                                       ", " + std::to_string(o.nv12Differing) + " bytes differ")
                                          .c_str());
    if (o.truth)
        std::printf("the orbit ends at the view of the truth %s: the last lossless frame scores "
                    "SSIM %.4f against it (RGB)\n",
                    a.truth.c_str(), o.losslessTruth);
    int settingWidth = 30;  // wide enough for the longest setting (x264 options make them long)
    for (const auto& row : rows) settingWidth = std::max(settingWidth, int(row.setting.size()));
    std::printf("\n%-16s %-*s %8s %9s %8s %9s %9s %8s %10s %10s%s\n", "codec", settingWidth,
                "setting", "Mbit/s", "KB/frame", "key KB", "SSIM", "SSIM min", "SSIM Y",
                "enc ms p50", "enc ms max", o.truth ? " SSIM truth" : "");
    for (const auto& row : rows) {
        std::printf("%-16s %-*s %8.2f %9.1f %8.1f %9.4f %9.4f %8.4f %10.2f %10.2f",
                    row.codec.c_str(), settingWidth, row.setting.c_str(), row.mbitS, row.frameKb,
                    row.keyKb, row.ssimMean, row.ssimMin, row.ssimY, row.encodeMsP50,
                    row.encodeMsMax);
        if (o.truth) std::printf(" %10.4f", row.ssimTruth);
        std::printf("\n");
    }
    std::printf(
        "(SSIM against the lossless frame in 4:2:0 Y'CbCr, planes weighted 4:1:1 as "
        "ffmpeg's ssim filter weights them; SSIM Y: luma alone%s)\n",
        o.truth ? "; SSIM truth: the last frame decoded against the truth, RGB" : "");
}

void writeJson(const VideoArgs& a, const std::string& glRenderer, const Orbit& o,
               const std::vector<Row>& rows) {
    const auto& choice = codec::video::encoderChoice();
    nlohmann::json j = {{"gl_renderer", glRenderer},
                        {"width", a.desc.width},
                        {"height", a.desc.height},
                        {"frames", a.frames},
                        {"fps", a.fps},
                        {"orbit_deg_s", a.orbitDegPerS},
                        {"quality", protocol::qualityToJson(a.desc.quality)},
                        {"encoder", choice.name},
                        {"encoder_note", choice.note},
                        {"nv12_pass_gpu_ms", median(o.nv12PassMs)},
                        {"nv12_gpu_cpu_max_diff", o.worstNv12Diff},
                        {"nv12_bytes_differing", o.nv12Differing},
                        {"rows", nlohmann::json::array()}};
    if (o.truth) {
        j["truth"] = a.truth;
        j["lossless_ssim_truth"] = o.losslessTruth;
    }
    for (const auto& row : rows) {
        j["rows"].push_back({{"codec", row.codec},
                             {"setting", row.setting},
                             {"mbit_s", row.mbitS},
                             {"kb_frame", row.frameKb},
                             {"key_kb", row.keyKb},
                             {"ssim_mean", row.ssimMean},
                             {"ssim_min", row.ssimMin},
                             {"ssim_y", row.ssimY},
                             {"encode_ms_p50", row.encodeMsP50},
                             {"encode_ms_max", row.encodeMsMax}});
        if (o.truth) j["rows"].back()["ssim_truth"] = row.ssimTruth;
    }
    std::ofstream(a.json) << j.dump(2) << "\n";
}

int runVideo(VideoArgs& a) {
    if (!codec::yuv::fits420(a.desc.width, a.desc.height))
        throw UsageError("--size: H.264 needs an even width and height");
    for (auto& params : a.x264Params)
        if (params == "-") params.clear();  // the preset alone
    for (const auto& preset : a.presets)
        for (const auto& params : a.x264Params)
            if (auto e = codec::video::x264OptionsError(preset, params); !e.empty())
                throw UsageError("--x264-params '" + params + "' with " + preset + ": " + e);
    render::Renderer r(a.opts);
    const std::string glRenderer = r.info().glRenderer;
    const Orbit o = renderOrbit(a, r);
    std::vector<Row> rows;
    for (const auto& preset : a.presets)
        for (const auto& params : a.x264Params)
            for (int crf : a.crfs)
                for (int kbps : a.bitratesKbps)
                    rows.push_back(h264Row(a, o, {preset, params, crf, kbps}));
    for (int q : a.jpegQualities) rows.push_back(jpegRow(a, o, q));
    printTable(a, glRenderer, o, rows);
    if (!a.json.empty()) writeJson(a, glRenderer, o, rows);
    return 0;
}

}  // namespace

Command addVideoCommand(CLI::App& root) {
    auto args = std::make_shared<VideoArgs>();
    VideoArgs& a = *args;
    a.opts.log = false;
    a.desc.width = 1920;
    a.desc.height = 1080;
    CLI::App* app = root.add_subcommand(
        "video",
        "H.264 against JPEG on a camera orbit: Mbit/s, SSIM against the lossless frame, "
        "encode ms, the GPU NV12 pass");
    addSizeOption(*app, a.desc, "frame size, even");
    app->add_option("--frames", a.frames, "frames of the orbit")
        ->check(CLI::Range(2, 10000))
        ->capture_default_str();
    app->add_option("--fps", a.fps, "frames a second the orbit is sampled and coded at")
        ->check(CLI::Range(1.0, 240.0))
        ->capture_default_str();
    app->add_option("--orbit-deg-s", a.orbitDegPerS, "camera orbit speed")
        ->check(CLI::Range(-3600.0, 3600.0))
        ->capture_default_str();
    app->add_option("--bitrates", a.bitratesKbps,
                    "H.264 bitrates in kbit/s, 0 = the default of the size")
        ->default_str(joined(a.bitratesKbps))
        ->delimiter(',')
        ->check(CLI::Range(0, 200000));
    app->add_option("--crfs", a.crfs, "libx264 constant qualities under each bitrate cap")
        ->default_str(joined(a.crfs))
        ->delimiter(',')
        ->check(CLI::Range(10, 40));
    app->add_option("--presets", a.presets, "libx264 presets")
        ->default_str(joined(a.presets))
        ->delimiter(',')
        ->check(CLI::IsMember({"ultrafast", "superfast", "veryfast", "faster", "fast", "medium"}));
    app->add_option("--x264-params", a.x264Params,
                    "libx264 options after each preset, x264's key=value:key=value; several "
                    "sets separated by ';', '-' for the preset alone")
        ->delimiter(';');
    app->add_option("--jpeg-qualities", a.jpegQualities, "JPEG rows beside them")
        ->default_str(joined(a.jpegQualities))
        ->delimiter(',')
        ->check(CLI::Range(1, 100));
    app->add_option("--threads", a.threads, "libx264 slice threads")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    app->add_option("--json", a.json, "write the table as JSON");
    app->add_option("--truth", a.truth,
                    "a truth of the framing view at the orbit's size (PNG or JPEG, e.g. bodhi "
                    "reference's): the orbit ends there and each row's last frame is scored "
                    "against it")
        ->check(CLI::ExistingFile);
    app->add_option("--gpu", a.opts.gpuIndex, "EGL device index")->check(CLI::Range(0, 64));
    addQualityOptions(*app, a.desc.quality);
    return {app, [args] { return runVideo(*args); }};
}

}  // namespace bodhi::app
