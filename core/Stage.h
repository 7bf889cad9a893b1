#pragma once
// The ten buffer stages (docs/stages.md), in pipeline order. Shared by every layer:
// a client names a stage, the server routes it, the renderer produces it.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace bodhi::core {

enum class Stage : std::uint8_t {
    Depth = 0,
    Normals,
    ShadowMoments,
    Shadow,
    Diffuse,
    Specular,
    Reflection,
    Composite,
    Ssao,
    Final,
};

inline constexpr std::size_t kStageCount = 10;

inline constexpr std::array<std::string_view, kStageCount> kStageNames = {
    "depth",   "normals",    "shadow_moments", "shadow", "diffuse",
    "specular", "reflection", "composite",      "ssao",   "final",
};

/// One line per stage: what its 8-bit view shows (the EXR keeps the raw floats).
inline constexpr std::array<std::string_view, kStageCount> kStageDescriptions = {
    "z/w of the camera view; 8-bit view shows linear view depth, near=black, far=white",
    "world-space normals after normal mapping; 8-bit view is 0.5*n+0.5",
    "light-space moments (mean, mean^2) of linear light depth; 8-bit view shows the mean",
    "VSM visibility of the directional light (Chebyshev bound, Poisson filtered); 1=lit",
    "albedo x sky irradiance (ambient diffuse, from an irradiance map) x sky occlusion, exposed and "
    "tone mapped",
    "Cook-Torrance specular of the directional light (GGX, Smith, Schlick), tone mapped",
    "the sky reflected by the specular lobe (the sky prefiltered over GGX lobes x the lobe's "
    "directional albedo, split sum) x sky occlusion, tone mapped",
    "all lighting combined: ambient, sun, point lights, specular, reflections, sky; tone mapped",
    "screen-space ambient occlusion after the depth-aware blur; 1=open",
    "post-processed output: SSAO applied (where sky occlusion is off), exposure, tone map, grading, edge blur; sRGB",
};

constexpr std::string_view stageName(Stage s) { return kStageNames[static_cast<std::size_t>(s)]; }

constexpr std::optional<Stage> stageFromName(std::string_view name) {
    for (std::size_t i = 0; i < kStageCount; ++i)
        if (kStageNames[i] == name) return static_cast<Stage>(i);
    return std::nullopt;
}

}  // namespace bodhi::core
