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
#include "core/Knobs.h"
#include "protocol/Json.h"

namespace bodhi::accuracy {
namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

double frameGpuMs(const core::FrameImage& f) {
    double ms = 0;
    for (const auto& p : f.passes)
        if (p.name != "view") ms += p.gpuMs;  // the 8-bit display views exist only for readback
    return ms;
}

}  // namespace

// The swept knobs: those of core::kQualityKnobs with sweep values, then the two that are
// not quality knobs.
constexpr std::array<double, 5> kJpegSweep{40, 60, 75, 85, 95};
constexpr std::array<double, 3> kScaleSweep{0.5, 0.75, 1.0};

void applyKnob(const std::string& knob, double v, core::Quality& q, int& jpeg, double& scale) {
    if (const auto* k = core::findKnob(knob); k && !k->sweep.empty())
        k->set(q, v);
    else if (knob == "jpeg_quality")
        jpeg = int(v);
    else if (knob == "resolution_scale")
        scale = v;
    else if (knob != "default")
        throw std::invalid_argument("unknown knob " + knob);
}

double knobValue(const std::string& knob, const core::Quality& q, int jpeg, double scale) {
    if (const auto* k = core::findKnob(knob)) return k->get(q);
    if (knob == "jpeg_quality") return jpeg;
    if (knob == "resolution_scale") return scale;
    return 0.0;
}

const std::vector<std::string>& knobNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const auto& k : core::kQualityKnobs)
            if (!k.sweep.empty()) n.emplace_back(k.wire);
        n.emplace_back("jpeg_quality");
        n.emplace_back("resolution_scale");
        return n;
    }();
    return names;
}

std::vector<double> knobValues(const std::string& knob) {
    if (const auto* k = core::findKnob(knob); k && !k->sweep.empty())
        return {k->sweep.begin(), k->sweep.end()};
    if (knob == "jpeg_quality") return {kJpegSweep.begin(), kJpegSweep.end()};
    if (knob == "resolution_scale") return {kScaleSweep.begin(), kScaleSweep.end()};
    throw std::invalid_argument("unknown knob " + knob);
}

core::FrameImage timedRender(const Evaluator& ev, const core::FrameDesc& d, const SweepOptions& o,
                             double& gpuMs, double& cpuMs) {
    core::FrameImage frame;
    gpuMs = cpuMs = std::numeric_limits<double>::infinity();
    // The GPU cost comes from served frames; the scoring render is then needed only once. The
    // first render is the one scored (a temporal desc's history grows with each).
    for (int r = 0; r < (o.costFromCpu ? std::max(o.repeats, 1) : 1); ++r) {
        timespec c0{}, c1{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
        core::FrameImage f = ev.render(d);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
        cpuMs = std::min(cpuMs, (c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6);
        gpuMs = std::min(gpuMs, frameGpuMs(f));
        if (r == 0) frame = std::move(f);
    }
    if (!o.costFromCpu) gpuMs = ev.servedGpuMs(d, o.repeats, o.costWarmupMs);
    return frame;
}

double scoreJpeg(const Evaluator& ev, const core::FrameImage& frame, int quality,
                 TermErrors& errors) {
    const core::StageImage* fin = nullptr;
    for (const auto& st : frame.stages)
        if (st.stage == core::Stage::Final) fin = &st;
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

namespace {
// Every term but the final's as not applicable (NaN: an empty CSV cell, no chart point).
void keepFinalOnly(TermErrors& e) {
    const double na = std::numeric_limits<double>::quiet_NaN();
    for (double* t :
         {&e.shadowMae, &e.shadowLitButDark, &e.shadowDarkButLit, &e.shadowOverShadowed,
          &e.shadowOverPenumbra, &e.aoMae, &e.aoRmse, &e.skyOcclusionMae, &e.diffuseRelMae,
          &e.specularRelMae, &e.reflectionRelMae, &e.specularMeanRatio, &e.reflectionMeanRatio,
          &e.pointLightsRelMae, &e.pointLightsMeanRatio})
        *t = na;
}
}  // namespace

std::vector<SweepRow> runSweep(const Evaluator& ev, const SweepOptions& o) {
    const SceneCase& sc = ev.sceneCase();
    std::vector<std::pair<std::string, double>> settings{{"default", 0}};
    for (const auto& k : knobNames()) {
        if (!o.knobs.empty() && std::find(o.knobs.begin(), o.knobs.end(), k) == o.knobs.end())
            continue;
        // The EVSM exponent changes nothing under VSM: swept only from an EVSM start.
        if (k == "evsm_exponent" && sc.desc.quality.shadowFilter != core::ShadowFilter::Evsm)
            continue;
        // Supersampling is scored only against the path-traced truth: against the top-quality
        // frame, rendered once a pixel, a supersampled frame can only look worse.
        if (k == "supersample" && !ev.finalAgainstTruth()) continue;
        for (double v : knobValues(k)) settings.emplace_back(k, v);
    }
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
        // The render scale applies only with temporal accumulation, which needs supersample 1.
        if (knob == "render_scale") row.quality.temporal = core::Temporal::Taa;
        const bool temporal = row.quality.temporal == core::Temporal::Taa;
        if (temporal) row.quality.supersample = 1;
        core::FrameDesc d = sc.desc;
        d.quality = row.quality;
        d.jpegQuality = row.jpegQuality;
        d.width = std::max(16, int(std::lround(sc.desc.width * row.resolutionScale)));
        d.height = std::max(16, int(std::lround(sc.desc.height * row.resolutionScale)));
        // A temporal frame is scored with the history a session's frame has: a run-up of
        // frames into a fresh history, then the scored (first timed) one.
        if (temporal) ev.runUpTemporalHistory(d, o.temporalFrames, o.orbitDegPerS);
        core::FrameImage frame = timedRender(ev, d, o, row.gpuMs, row.cpuMs);
        row.errors = ev.score(frame, row.quality);
        // A jittered frame's G-buffer stages sit up to half a pixel off the pixel centres their
        // truths are traced through: of a temporal row only the resolved final compares.
        if (temporal) keepFinalOnly(row.errors);
        row.costMs = o.costFromCpu ? row.cpuMs : row.gpuMs;
        // The final term as sent (TurboJPEG's decode stands for both encoders). On the CPU cost
        // the encode is the encoder's wall time; the GPU cost has the GPU encoder's in it.
        if (knob == "jpeg_quality") {
            const double encodeMs = scoreJpeg(ev, frame, row.jpegQuality, row.errors);
            if (o.costFromCpu) row.costMs += encodeMs;
        }
        rows.push_back(row);
        if (o.progress) {
            double el =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            // A scaled frame has no diffuse score (its truth is full-size), a temporal frame only
            // a final one: said, not "nan".
            char diffuse[32] = "n/a";
            if (std::isfinite(row.errors.diffuseRelMae))
                std::snprintf(diffuse, sizeof diffuse, "%.4f", row.errors.diffuseRelMae);
            const double eta = el / double(s + 1) * double(settings.size() - s - 1);
            std::fprintf(stderr,
                         "  sweep %s [%zu/%zu] %s=%g: %.1f ms, shadow %.4f, ao %.4f, diffuse %s, "
                         "final %.2f dB / %.4f / FLIP %.4f (%.0f s, ETA %.0f s)\n",
                         sc.name.c_str(), s + 1, settings.size(), knob.c_str(), value, row.costMs,
                         row.errors.shadowMae, row.errors.aoMae, diffuse, row.errors.finalPsnr,
                         row.errors.finalSsim, row.errors.finalFlip, el, eta);
        }
    }
    return rows;
}

namespace {
// CSV columns: scene, knob, value, every swept setting (knobNames(), wire names; enums by name),
// then the costs and errors.
constexpr std::array<std::string_view, 12> kResultColumns{"gpu_ms",
                                                          "cpu_ms",
                                                          "cost_ms",
                                                          "shadow_mae",
                                                          "shadow_lit_but_dark",
                                                          "shadow_dark_but_lit",
                                                          "ao_mae",
                                                          "ao_rmse",
                                                          "diffuse_rel_mae",
                                                          "final_psnr",
                                                          "final_ssim",
                                                          "final_flip"};

std::string csvHeader() {
    std::string h = "scene,knob,value";
    for (const auto& k : knobNames()) h += "," + k;
    for (auto c : kResultColumns) h += "," + std::string(c);
    return h;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

// A setting's cell: enums by name, numbers %g.
std::string settingCell(const std::string& knob, const SweepRow& r) {
    const auto* k = core::findKnob(knob);
    if (k && k->kind() == core::QualityKnob::Kind::Enum)
        return std::string(k->name(int(k->get(r.quality))));
    return fmt("%g", knobValue(knob, r.quality, r.jpegQuality, r.resolutionScale));
}

double settingValue(const std::string& knob, const std::string& cell) {
    const auto* k = core::findKnob(knob);
    if (k && k->kind() == core::QualityKnob::Kind::Enum) {
        int i = core::enumIndex(k->names, cell);
        if (i < 0) throw std::invalid_argument(cell);
        return i;
    }
    return std::stod(cell);
}

std::array<double*, 12> resultFields(SweepRow& r) {
    auto& e = r.errors;
    return {&r.gpuMs,
            &r.cpuMs,
            &r.costMs,
            &e.shadowMae,
            &e.shadowLitButDark,
            &e.shadowDarkButLit,
            &e.aoMae,
            &e.aoRmse,
            &e.diffuseRelMae,
            &e.finalPsnr,
            &e.finalSsim,
            &e.finalFlip};
}
}  // namespace

void writeCsv(const std::string& path, const std::vector<SweepRow>& rows) {
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << csvHeader() << "\n";
    for (auto r : rows) {
        out << r.scene << ',' << r.knob << ',' << fmt("%g", r.value);
        for (const auto& k : knobNames()) out << ',' << settingCell(k, r);
        std::size_t i = 0;
        // A term that does not apply (diffuse of a scaled frame) is left empty, never "nan".
        for (double* v : resultFields(r))
            out << ',' << (std::isfinite(*v) ? fmt(i++ < 3 ? "%.3f" : "%.6f", *v) : (++i, ""));
        out << "\n";
    }
}

namespace {
std::vector<std::string> csvCells(const std::string& line) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    return f;
}

// What each column of a CSV header holds: a setting (a knobNames() entry) or a result. Columns
// are found by name, so a CSV from before a knob was swept still reads (that knob keeps its
// default); a column this build does not know makes it not a bodhi quality CSV.
struct CsvLayout {
    std::vector<std::string> settings;  ///< per column from the fourth: a knob, or "" for results
    std::array<int, kResultColumns.size()> result{};  ///< each result's column
};

CsvLayout csvLayout(const std::string& header, const std::string& path) {
    const std::vector<std::string> cols = csvCells(header);
    const auto bad = [&] { return std::runtime_error(path + ": not a bodhi quality CSV"); };
    if (cols.size() < 3 || cols[0] != "scene" || cols[1] != "knob" || cols[2] != "value")
        throw bad();
    CsvLayout l;
    l.result.fill(-1);
    const auto& knobs = knobNames();
    for (std::size_t c = 3; c < cols.size(); ++c) {
        const auto r = std::find(kResultColumns.begin(), kResultColumns.end(), cols[c]);
        if (r != kResultColumns.end()) {
            l.result[std::size_t(r - kResultColumns.begin())] = int(c);
            l.settings.emplace_back();
        } else if (std::find(knobs.begin(), knobs.end(), cols[c]) != knobs.end()) {
            l.settings.push_back(cols[c]);
        } else {
            throw bad();
        }
    }
    for (int c : l.result)
        if (c < 0) throw bad();
    return l;
}
}  // namespace

std::vector<SweepRow> readCsv(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::string line;
    std::getline(in, line);
    const CsvLayout layout = csvLayout(line, path);
    std::vector<SweepRow> rows;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        const std::vector<std::string> f = csvCells(line);
        if (f.size() != 3 + layout.settings.size())
            throw std::runtime_error(path + ": bad row '" + line + "'");
        SweepRow r;
        r.scene = f[0];
        r.knob = f[1];
        try {
            r.value = std::stod(f[2]);
            for (std::size_t c = 0; c < layout.settings.size(); ++c)
                if (const std::string& k = layout.settings[c]; !k.empty())
                    applyKnob(k, settingValue(k, f[3 + c]), r.quality, r.jpegQuality,
                              r.resolutionScale);
            std::size_t i = 0;
            for (double* v : resultFields(r)) {
                const std::string& cell = f[std::size_t(layout.result[i++])];
                *v = cell.empty() || cell == "nan" ? std::nan("") : std::stod(cell);
            }
        } catch (const std::invalid_argument&) {
            throw std::runtime_error(path + ": bad row '" + line + "'");
        }
        rows.push_back(r);
    }
    return rows;
}

void writeJson(const std::string& path, const std::vector<SweepRow>& rows) {
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& r : rows)
        arr.push_back(withSettings({{"scene", r.scene},
                                    {"knob", r.knob},
                                    {"value", r.value},
                                    {"gpu_ms", r.gpuMs},
                                    {"cpu_ms", r.cpuMs},
                                    {"cost_ms", r.costMs},
                                    {"errors", toJson(r.errors)}},
                                   r.quality, r.jpegQuality, r.resolutionScale));
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << arr.dump(2) << "\n";
}

}  // namespace bodhi::accuracy
