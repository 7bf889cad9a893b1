#include "server/RenderCost.h"

#include <algorithm>
#include <cstdio>

#include "core/Stage.h"

namespace bodhi::server {

using core::FrameDesc;

namespace {

/// What a desc asks of the passes, in each row's unit: millions of pixels, texels or taps.
struct Work {
    double shaded = 0;  ///< pixels rendered: width x height x supersample^2
    double out = 0;     ///< pixels sent: width x height
    double stages = 1;
    double views = 0;  ///< stages other than final (each a display view)
    double lights = 0;
    double shadowTexels = 0;   ///< the moments map's texels x its moments / 2 (0: reused)
    double skyDirections = 0;  ///< depth maps of the sky, one a direction (0: off or reused)
    double skyMapTexels = 0;   ///< their texels
    double skyTraced = 0;      ///< pixels traced x directions (off: one direction)
    double skyUp = 0;          ///< pixels upsampled (0: off or at scale 1)
    double taps = 0, ssao = 0, blur = 0;
};

Work workOf(const FrameDesc& d, bool momentsReused, bool skyMapsReused) {
    Work w;
    const double ss = std::max(d.quality.supersample, 1);
    w.out = double(d.width) * d.height / 1e6;
    w.shaded = w.out * ss * ss;
    w.stages = std::max<double>(1, double(d.stages.size()));
    w.views = double(std::count_if(d.stages.begin(), d.stages.end(),
                                   [](core::Stage s) { return s != core::Stage::Final; }));
    w.lights = std::max(d.pointLights.count, 0);
    const double side = d.quality.shadowMapSize;
    if (!momentsReused)
        w.shadowTexels = side * side / 1e6 *
                         (d.quality.shadowFilter == core::ShadowFilter::Evsm ? 2.0 : 1.0);
    if (d.quality.skyOcclusion) {
        const double dirs = d.quality.skyOcclusionDirections;
        const double size = d.quality.skyOcclusionSize;
        const double scale = std::max(d.quality.skyOcclusionScale, 1);
        if (!skyMapsReused) {
            w.skyDirections = dirs;
            w.skyMapTexels = dirs * size * size / 1e6;
        }
        w.skyTraced = w.shaded / (scale * scale) * dirs;
        w.skyUp = scale > 1 ? w.shaded : 0.0;
    } else {
        w.skyTraced = w.shaded;  // off, the pass still runs: one direction's worth
    }
    w.taps = w.shaded * std::max(d.quality.poissonTaps, 1);
    w.ssao = w.shaded * std::max(d.quality.ssaoSamples, 1);
    w.blur = w.shaded * std::max(d.quality.ssaoBlurTaps, 1);
    return w;
}

/// One row of the model: fixed ms + ms per unit (Work's millions). The priors are llvmpipe on 2
/// shared cores (docs/security.md, "Render time"): half what was measured there at load 5, about
/// 1.5 times what it measured unloaded.
struct RowSpec {
    std::string_view name;
    double fixedMs;
    double msPerUnit;
    double (*units)(const Work&, const FrameDesc&);
};

double encodedStages(const FrameDesc& d, core::ImageFormat f) {
    if (d.format == f) return std::max<double>(1, double(d.stages.size()));
    // A video frame's other stages are JPEG.
    if (f == core::ImageFormat::Jpeg && core::isVideo(d.format))
        return std::max<double>(0, double(d.stages.size()) - 1);
    return 0;
}

// clang-format off
constexpr RowSpec kRenderRows[] = {
    {"gbuffer",          100, 2500, [](const Work& w, const FrameDesc&) { return w.shaded; }},
    {"shadow_moments",    10,   50, [](const Work& w, const FrameDesc&) { return w.shadowTexels; }},
    // A depth map of the scene per direction: the draw, more than the texels, is the cost.
    {"sky_visibility",    10,   50, [](const Work& w, const FrameDesc&) { return w.skyDirections + w.skyMapTexels; }},
    {"shadow",             5,   60, [](const Work& w, const FrameDesc&) { return w.taps; }},
    {"sky_occlusion",      5,   30, [](const Work& w, const FrameDesc&) { return w.skyTraced; }},
    {"sky_occlusion_up",   5,  300, [](const Work& w, const FrameDesc&) { return w.skyUp; }},
    {"diffuse",            5,  200, [](const Work& w, const FrameDesc&) { return w.shaded; }},
    {"specular",           5,  250, [](const Work& w, const FrameDesc&) { return w.shaded; }},
    {"reflection",         5,  300, [](const Work& w, const FrameDesc&) { return w.shaded; }},
    {"light_cull",         5, 3500, [](const Work& w, const FrameDesc&) { return w.shaded * (w.lights + 1) / 256; }},
    {"composite",          5,   35, [](const Work& w, const FrameDesc&) { return w.shaded * (w.lights + 1); }},
    {"ssao_raw",           5,  100, [](const Work& w, const FrameDesc&) { return w.ssao; }},
    {"ssao",               5,   25, [](const Work& w, const FrameDesc&) { return w.blur; }},
    {"post_grade",         5,  400, [](const Work& w, const FrameDesc&) { return w.shaded; }},
    {"final",             10, 3500, [](const Work& w, const FrameDesc&) { return w.shaded; }},
    {"view",               5,  500, [](const Work& w, const FrameDesc&) { return w.out * w.views; }},
    {"jpeg",              10,  750, [](const Work& w, const FrameDesc& d) { return d.format == core::ImageFormat::Jpeg ? w.out : 0.0; }},
    {"nv12",               5,  500, [](const Work& w, const FrameDesc& d) { return core::isVideo(d.format) ? w.out : 0.0; }},
    {"readback",           1,    5, [](const Work& w, const FrameDesc&) { return w.out * w.stages; }},
};
constexpr RowSpec kEncodeRows[] = {
    {"turbojpeg",          1,   20, [](const Work& w, const FrameDesc& d) { return w.out * encodedStages(d, core::ImageFormat::Jpeg); }},
    {"png",                2,  500, [](const Work& w, const FrameDesc& d) { return w.out * encodedStages(d, core::ImageFormat::Png); }},
    {"exr",                2,  500, [](const Work& w, const FrameDesc& d) { return w.out * encodedStages(d, core::ImageFormat::Exr); }},
    {"libx264",            2,   50, [](const Work& w, const FrameDesc& d) { return core::isVideo(d.format) ? w.out : 0.0; }},
};
// clang-format on
/// A pass the table does not name: priced like a screen pass, per pixel rendered.
constexpr RowSpec kUnknownPass = {"", 5, 500,
                                  [](const Work& w, const FrameDesc&) { return w.shaded; }};

const RowSpec* findSpec(std::string_view name) {
    for (const auto& r : kRenderRows)
        if (r.name == name) return &r;
    for (const auto& r : kEncodeRows)
        if (r.name == name) return &r;
    return nullptr;
}

double priorMs(const RowSpec& r, double units) {
    return units > 0.0 ? r.fixedMs + r.msPerUnit * units : 0.0;
}

/// What the renderer's cached passes depend on (Pipeline's moments and sky-map keys, as far as
/// the desc tells): a frame whose key matches the last frame's reuses them.
std::string momentsKeyOf(const FrameDesc& d) {
    const auto& q = d.quality;
    if (q.shadowFit != core::ShadowFit::Scene) return {};  // follows the camera
    char buf[160];
    std::snprintf(buf, sizeof buf, "%d %d %g %g %g %g %d %g", q.shadowMapSize, int(q.shadowFilter),
                  q.evsmExponent, d.light.direction[0], d.light.direction[1], d.light.direction[2],
                  int(q.raster), q.lodPixels);
    return d.scene + " " + buf;
}
std::string skyMapsKeyOf(const FrameDesc& d) {
    return d.scene + " " + std::to_string(d.quality.skyOcclusionDirections) + " " +
           std::to_string(d.quality.skyOcclusionSize);
}

}  // namespace

double RenderCostModel::Row::scale() const {
    const std::size_t n = std::min(count, kSamples);
    if (n == 0) return 1.0;
    std::array<double, kSamples> s{};
    std::copy_n(ratios.begin(), n, s.begin());
    std::nth_element(s.begin(), s.begin() + n / 2, s.begin() + n);
    const double median = s[n / 2];
    return count < kMinSamples ? std::max(median, 1.0) : median;
}

void RenderCostModel::Row::add(double ratio) {
    ratios[count % kSamples] = ratio;
    ++count;
}

CostPrediction RenderCostModel::predict(const FrameDesc& desc) const {
    CostPrediction p;
    std::lock_guard lock(mMutex);
    double encodeMs = 0.0;
    p.renderMs = predictLocked(desc, p.dearest, encodeMs);
    p.encodeMs = encodeMs;
    return p;
}

double RenderCostModel::predictLocked(const FrameDesc& desc, std::string& dearest,
                                      double& encodeMs) const {
    const std::string moments = momentsKeyOf(desc);
    const Work w = workOf(desc, !moments.empty() && moments == mLastMoments,
                          skyMapsKeyOf(desc) == mLastSkyMaps);
    double renderMs = 0.0, most = -1.0;
    auto add = [&](std::string_view name, const RowSpec& spec, double& sum) {
        const auto it = mRows.find(name);
        const double ms =
            priorMs(spec, spec.units(w, desc)) * (it == mRows.end() ? 1.0 : it->second.scale());
        sum += ms;
        if (ms > most) {
            most = ms;
            char buf[96];
            std::snprintf(buf, sizeof buf, "%.*s %.0f ms", int(name.size()), name.data(), ms);
            dearest = buf;
        }
    };
    for (const auto& r : kRenderRows) add(r.name, r, renderMs);
    for (const auto& r : kEncodeRows) add(r.name, r, encodeMs);
    // Passes the renderer reported that the table does not know.
    for (const auto& [name, row] : mRows)
        if (!findSpec(name)) add(name, kUnknownPass, renderMs);
    return renderMs;
}

void RenderCostModel::observe(const FrameDesc& desc, const core::FrameImage& image) {
    if (!image.ok()) return;
    // Priced as drawn: the cached passes' rows learn only from frames that ran them.
    const Work w = workOf(desc, false, false);
    // A pass that runs more than once a frame (a view per stage) is one sample of its sum.
    std::map<std::string, double, std::less<>> passMs;
    // A name in parentheses spans a frame timed as a whole, not a pass.
    for (const auto& p : image.passes)
        if (!p.name.empty() && p.name.front() != '(') passMs[p.name] += p.gpuMs;
    if (!passMs.empty()) passMs["readback"] = image.readbackMs;
    std::lock_guard lock(mMutex);
    // Whatever it drew, the renderer now holds this desc's moments and sky maps.
    mLastMoments = momentsKeyOf(desc);
    mLastSkyMaps = skyMapsKeyOf(desc);
    for (const auto& [name, ms] : passMs) {
        const RowSpec* spec = findSpec(name);
        const double prior =
            priorMs(spec ? *spec : kUnknownPass, (spec ? *spec : kUnknownPass).units(w, desc));
        if (prior <= 0.0) continue;
        mRows[name].add(ms / prior);
    }
}

void RenderCostModel::observeEncode(core::Encoder encoder, double pixels, double ms) {
    const RowSpec* spec = findSpec(core::encoderName(encoder));
    if (!spec || pixels <= 0.0) return;  // the GPU's JPEG is the "jpeg" pass
    const double prior = priorMs(*spec, pixels / 1e6);
    std::lock_guard lock(mMutex);
    mRows[std::string(spec->name)].add(ms / prior);
}

double RenderCostModel::scale(std::string_view row) const {
    std::lock_guard lock(mMutex);
    const auto it = mRows.find(row);
    return it == mRows.end() ? 1.0 : it->second.scale();
}

}  // namespace bodhi::server
