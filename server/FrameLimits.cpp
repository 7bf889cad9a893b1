#include "server/FrameLimits.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "server/Http.h"

namespace bodhi::server {

using core::FrameDesc;

FrameDesc FrameLimits::admit(const FrameDesc& d) const {
    checkSize(d);
    checkNames(d);
    FrameDesc applied = d;
    try {
        autoQuality.check(d);
        autoQuality.apply(applied);
    } catch (const core::AutoQualityUnavailable& e) {
        throw ApiError(503, "auto_quality_unavailable", e.what(), "quality");
    }
    checkCost(applied);
    return applied;
}

void FrameLimits::checkSize(const FrameDesc& d) const {
    const int maxSide = std::min(config.maxSize, renderer.maxImageSide);
    if (d.width > maxSide)
        throw ApiError(413, "too_large",
                       "width over this server's limit of " + std::to_string(maxSide), "width");
    if (d.height > maxSide)
        throw ApiError(413, "too_large",
                       "height over this server's limit of " + std::to_string(maxSide), "height");
    // A supersampled frame is rendered at that multiple of its size: the limit holds for it.
    const int ss = std::max(d.quality.supersample, 1);
    if (ss > 1 && (std::int64_t(d.width) * ss > maxSide || std::int64_t(d.height) * ss > maxSide))
        throw ApiError(413, "too_large",
                       "width and height x quality.supersample (the size it renders at) over this "
                       "server's limit of " +
                           std::to_string(maxSide),
                       "quality.supersample");
    // Every stage is a full-size readback: bound the pixels one frame may pull off the GPU.
    const double pixels = double(d.width) * d.height * double(d.stages.size());
    if (pixels > double(maxSide) * maxSide * 2.0)
        throw ApiError(413, "too_large", "too many stages at this size", "stages");
}

void FrameLimits::checkNames(const FrameDesc& d) const {
    auto known = [](const std::vector<std::string>& names, const std::string& n) {
        return n == "default" || names.empty() ||
               std::find(names.begin(), names.end(), n) != names.end();
    };
    if (renderer.sceneList && d.scene != "default") {
        // The library follows its folder: what it lists now, not what it held at start-up.
        const auto entries = renderer.sceneList();
        const auto e =
            std::find_if(entries.begin(), entries.end(),
                         [&](const core::SceneEntry& x) { return x.name == d.scene; });
        if (e == entries.end())
            throw ApiError(404, "unknown_scene", "unknown scene '" + d.scene + "'", "scene");
        if (e->state == "refused")
            throw ApiError(422, "scene_refused", "scene '" + d.scene + "' was refused: " + e->error,
                           "scene");
    } else if (!known(renderer.scenes, d.scene)) {
        throw ApiError(404, "unknown_scene", "unknown scene '" + d.scene + "'", "scene");
    }
    if (!known(renderer.skies, d.sky))
        throw ApiError(404, "unknown_sky", "unknown sky '" + d.sky + "'", "sky");
}

void FrameLimits::checkCost(const FrameDesc& applied) const {
    // One request must not hold the render thread for seconds while cheap ones wait behind it.
    const CostPrediction c = cost.predict(applied);
    if (c.totalMs() > config.maxRenderMs) {
        char buf[240];
        std::snprintf(buf, sizeof buf,
                      "predicted %.0f ms on this device (render %.0f, encode %.0f; dearest: %s), "
                      "over this server's budget of %.0f ms (--max-render-ms)",
                      c.totalMs(), c.renderMs, c.encodeMs, c.dearest.c_str(), config.maxRenderMs);
        throw ApiError(413, "too_costly", buf);
    }
}

}  // namespace bodhi::server
