#include "accuracy/Sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "accuracy/JsonOut.h"
#include "codec/ImageCodec.h"

namespace bodhi::accuracy {
namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

double frameGpuMs(const protocol::FrameImage& f) {
    double ms = 0;
    for (const auto& p : f.passes)
        if (p.name != "view") ms += p.gpuMs;  // the 8-bit display views exist only for readback
    return ms;
}

}  // namespace

void applyKnob(const std::string& knob, double v, protocol::Quality& q, int& jpeg, double& scale) {
    if (knob == "shadowMapSize")
        q.shadowMapSize = int(v);
    else if (knob == "poissonTaps")
        q.poissonTaps = int(v);
    else if (knob == "bleedReduction")
        q.bleedReduction = float(v);
    else if (knob == "ssaoSamples")
        q.ssaoSamples = int(v);
    else if (knob == "ssaoRadius")
        q.ssaoRadius = float(v);
    else if (knob == "ssaoBlurTaps")
        q.ssaoBlurTaps = int(v);
    else if (knob == "ssaoMethod")
        q.ssaoMethod = protocol::SsaoMethod(int(v));
    else if (knob == "jpegQuality")
        jpeg = int(v);
    else if (knob == "resolutionScale")
        scale = v;
    else if (knob != "default")
        throw std::invalid_argument("unknown knob " + knob);
}

double knobValue(const std::string& knob, const protocol::Quality& q, int jpeg, double scale) {
    if (knob == "shadowMapSize") return q.shadowMapSize;
    if (knob == "poissonTaps") return q.poissonTaps;
    if (knob == "bleedReduction") return double(float(q.bleedReduction));
    if (knob == "ssaoSamples") return q.ssaoSamples;
    if (knob == "ssaoRadius") return double(float(q.ssaoRadius));
    if (knob == "ssaoBlurTaps") return q.ssaoBlurTaps;
    if (knob == "ssaoMethod") return int(q.ssaoMethod);
    if (knob == "jpegQuality") return jpeg;
    if (knob == "resolutionScale") return scale;
    return 0.0;
}

const std::vector<std::string>& knobNames() {
    static const std::vector<std::string> names = {
        "shadowMapSize", "poissonTaps", "bleedReduction", "ssaoSamples",    "ssaoRadius",
        "ssaoBlurTaps",  "ssaoMethod",  "jpegQuality",    "resolutionScale"};
    return names;
}

std::vector<double> knobValues(const std::string& knob) {
    if (knob == "shadowMapSize") return {256, 512, 1024, 2048, 4096};
    if (knob == "poissonTaps") return {1, 4, 8, 12, 16, 24, 32};
    if (knob == "bleedReduction") return {0.0, 0.1, 0.2, 0.3, 0.5, 0.7};
    if (knob == "ssaoSamples") return {4, 8, 10, 16, 32, 64};
    if (knob == "ssaoRadius") return {0.15, 0.25, 0.35, 0.5, 0.75};
    if (knob == "ssaoBlurTaps") return {0, 4, 9, 16, 25};
    if (knob == "ssaoMethod") return {0, 1};  // its index in protocol::kSsaoMethodNames
    if (knob == "jpegQuality") return {40, 60, 75, 85, 95};
    if (knob == "resolutionScale") return {0.5, 0.75, 1.0};
    throw std::invalid_argument("unknown knob " + knob);
}

protocol::FrameImage timedRender(const Evaluator& ev, const protocol::FrameDesc& d, int repeats,
                                 double& gpuMs, double& cpuMs) {
    protocol::FrameImage frame;
    gpuMs = cpuMs = std::numeric_limits<double>::infinity();
    for (int r = 0; r < std::max(repeats, 1); ++r) {
        timespec c0{}, c1{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
        frame = ev.render(d);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
        cpuMs = std::min(cpuMs, (c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6);
        gpuMs = std::min(gpuMs, frameGpuMs(frame));
    }
    return frame;
}

double scoreJpeg(const Evaluator& ev, const protocol::FrameImage& frame, int quality,
                 TermErrors& errors) {
    const protocol::StageImage* fin = nullptr;
    for (const auto& st : frame.stages)
        if (st.stage == protocol::Stage::Final) fin = &st;
    if (!fin) throw std::runtime_error("scoreJpeg: the frame has no final stage");
    std::vector<double> enc;
    std::vector<std::uint8_t> bytes;
    for (int r = 0; r < 5; ++r) {
        auto e0 = std::chrono::steady_clock::now();
        bytes = codec::encodeJpeg(fin->rgba8, fin->width, fin->height, quality);
        enc.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - e0)
                .count());
    }
    auto decoded = codec::decodeJpeg(bytes);
    ev.scoreFinal(rgb8ToImage(decoded.rgba8, decoded.width, decoded.height), errors);
    return median(enc);
}

std::vector<SweepRow> runSweep(const Evaluator& ev, const SweepOptions& o) {
    const SceneCase& sc = ev.sceneCase();
    std::vector<std::pair<std::string, double>> settings{{"default", 0}};
    for (const auto& k : knobNames())
        for (double v : knobValues(k)) settings.emplace_back(k, v);
    std::vector<SweepRow> rows;
    auto t0 = std::chrono::steady_clock::now();
    for (std::size_t s = 0; s < settings.size(); ++s) {
        const auto& [knob, value] = settings[s];
        SweepRow row;
        row.scene = sc.name;
        row.knob = knob;
        row.value = value;
        row.quality = sc.desc.quality;
        row.jpegQuality = sc.desc.jpegQuality;
        applyKnob(knob, value, row.quality, row.jpegQuality, row.resolutionScale);
        protocol::FrameDesc d = sc.desc;
        d.quality = row.quality;
        d.width = std::max(16, int(std::lround(sc.desc.width * row.resolutionScale)));
        d.height = std::max(16, int(std::lround(sc.desc.height * row.resolutionScale)));
        protocol::FrameImage frame = timedRender(ev, d, o.repeats, row.gpuMs, row.cpuMs);
        row.costMs = o.costFromCpu ? row.cpuMs : row.gpuMs;
        row.errors = ev.score(frame, row.quality.ssaoRadius);
        // JPEG is CPU work after readback: its cost is the encoder's wall time.
        if (knob == "jpegQuality") row.costMs += scoreJpeg(ev, frame, row.jpegQuality, row.errors);
        rows.push_back(row);
        if (o.progress) {
            double el =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            // A scaled frame has no diffuse score (its truth is full-size): said, not "nan".
            char diffuse[32] = "n/a (scaled)";
            if (std::isfinite(row.errors.diffuseRelMae))
                std::snprintf(diffuse, sizeof diffuse, "%.4f", row.errors.diffuseRelMae);
            const double eta = el / double(s + 1) * double(settings.size() - s - 1);
            std::fprintf(stderr,
                         "  sweep %s [%zu/%zu] %s=%g: %.1f ms, shadow %.4f, ao %.4f, diffuse %s, "
                         "final %.2f dB / %.4f (%.0f s, ETA %.0f s)\n",
                         sc.name.c_str(), s + 1, settings.size(), knob.c_str(), value, row.costMs,
                         row.errors.shadowMae, row.errors.aoMae, diffuse, row.errors.finalPsnr,
                         row.errors.finalSsim, el, eta);
        }
    }
    return rows;
}

namespace {
const char* kCsvHeader =
    "scene,knob,value,shadowMapSize,poissonTaps,bleedReduction,ssaoSamples,ssaoRadius,"
    "ssaoBlurTaps,jpegQuality,resolutionScale,gpuMs,cpuMs,costMs,shadowMae,shadowLitButDark,"
    "shadowDarkButLit,aoMae,aoRmse,diffuseRelMae,finalPsnr,finalSsim,ssaoMethod";
}

void writeCsv(const std::string& path, const std::vector<SweepRow>& rows) {
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << kCsvHeader << "\n";
    char buf[512];
    for (const auto& r : rows) {
        const auto& q = r.quality;
        const auto& e = r.errors;
        // A term that does not apply (diffuse of a scaled frame) is left empty, never "nan".
        char diffuse[32] = "";
        if (std::isfinite(e.diffuseRelMae))
            std::snprintf(diffuse, sizeof diffuse, "%.6f", e.diffuseRelMae);
        std::snprintf(buf, sizeof buf,
                      "%s,%s,%g,%d,%d,%g,%d,%g,%d,%d,%g,%.3f,%.3f,%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%s,"
                      "%.3f,%.6f,%s\n",
                      r.scene.c_str(), r.knob.c_str(), r.value, q.shadowMapSize, q.poissonTaps,
                      q.bleedReduction, q.ssaoSamples, q.ssaoRadius, q.ssaoBlurTaps, r.jpegQuality,
                      r.resolutionScale, r.gpuMs, r.cpuMs, r.costMs, e.shadowMae,
                      e.shadowLitButDark, e.shadowDarkButLit, e.aoMae, e.aoRmse, diffuse,
                      e.finalPsnr, e.finalSsim,
                      std::string(protocol::kSsaoMethodNames[int(q.ssaoMethod)]).c_str());
        out << buf;
    }
}

std::vector<SweepRow> readCsv(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::string line;
    std::getline(in, line);
    if (line != kCsvHeader) throw std::runtime_error(path + ": not a bodhi quality CSV");
    std::vector<SweepRow> rows;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
        if (f.size() != 23) throw std::runtime_error(path + ": bad row '" + line + "'");
        SweepRow r;
        r.scene = f[0];
        r.knob = f[1];
        r.value = std::stod(f[2]);
        r.quality.shadowMapSize = std::stoi(f[3]);
        r.quality.poissonTaps = std::stoi(f[4]);
        r.quality.bleedReduction = std::stof(f[5]);
        r.quality.ssaoSamples = std::stoi(f[6]);
        r.quality.ssaoRadius = std::stof(f[7]);
        r.quality.ssaoBlurTaps = std::stoi(f[8]);
        r.jpegQuality = std::stoi(f[9]);
        r.resolutionScale = std::stod(f[10]);
        r.gpuMs = std::stod(f[11]);
        r.cpuMs = std::stod(f[12]);
        r.costMs = std::stod(f[13]);
        auto& e = r.errors;
        e.shadowMae = std::stod(f[14]);
        e.shadowLitButDark = std::stod(f[15]);
        e.shadowDarkButLit = std::stod(f[16]);
        e.aoMae = std::stod(f[17]);
        e.aoRmse = std::stod(f[18]);
        e.diffuseRelMae = f[19].empty() || f[19] == "nan" ? std::nan("") : std::stod(f[19]);
        e.finalPsnr = std::stod(f[20]);
        e.finalSsim = std::stod(f[21]);
        int method = protocol::enumIndex(protocol::kSsaoMethodNames, f[22]);
        if (method < 0) throw std::runtime_error(path + ": bad row '" + line + "'");
        r.quality.ssaoMethod = protocol::SsaoMethod(method);
        rows.push_back(r);
    }
    return rows;
}

void writeJson(const std::string& path, const std::vector<SweepRow>& rows) {
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& r : rows)
        arr.push_back({{"scene", r.scene},
                       {"knob", r.knob},
                       {"value", r.value},
                       {"quality", toJson(r.quality)},
                       {"jpegQuality", r.jpegQuality},
                       {"resolutionScale", r.resolutionScale},
                       {"gpuMs", r.gpuMs},
                       {"cpuMs", r.cpuMs},
                       {"costMs", r.costMs},
                       {"errors", toJson(r.errors)}});
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << arr.dump(2) << "\n";
}

}  // namespace bodhi::accuracy
