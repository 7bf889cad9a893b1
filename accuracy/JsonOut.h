#pragma once
// JSON shapes of the accuracy results, shared by the sweep files and the auto-quality file.
// Internal to accuracy/ (nlohmann_json is a private dependency).
#include <cmath>

#include <nlohmann/json.hpp>

#include "accuracy/Evaluation.h"
#include "protocol/Json.h"

namespace bodhi::accuracy {

inline nlohmann::json finiteOrNull(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

/// The settings of a sweep row or an auto choice, merged into `j`: the knobs, the JPEG quality
/// and the resolution scale under their wire names.
inline nlohmann::json withSettings(nlohmann::json j, const core::Quality& q, int jpegQuality,
                                   double resolutionScale) {
    j["quality"] = protocol::qualityToJson(q);
    j["jpeg_quality"] = jpegQuality;
    j["resolution_scale"] = resolutionScale;
    return j;
}

inline nlohmann::json toJson(const TermErrors& e) {
    return {{"shadow_mae", e.shadowMae},
            {"shadow_lit_but_dark", e.shadowLitButDark},
            {"shadow_dark_but_lit", e.shadowDarkButLit},
            {"shadow_misclassified_over_shadowed", e.shadowOverShadowed},
            {"shadow_misclassified_over_penumbra", e.shadowOverPenumbra},
            {"ao_mae", e.aoMae},
            {"ao_rmse", e.aoRmse},
            {"sky_occlusion_mae", finiteOrNull(e.skyOcclusionMae)},
            {"diffuse_rel_mae", finiteOrNull(e.diffuseRelMae)},
            {"specular_rel_mae", finiteOrNull(e.specularRelMae)},
            {"reflection_rel_mae", finiteOrNull(e.reflectionRelMae)},
            {"specular_mean_ratio", finiteOrNull(e.specularMeanRatio)},
            {"reflection_mean_ratio", finiteOrNull(e.reflectionMeanRatio)},
            {"point_lights_rel_mae", finiteOrNull(e.pointLightsRelMae)},
            {"point_lights_mean_ratio", finiteOrNull(e.pointLightsMeanRatio)},
            {"final_psnr", finiteOrNull(e.finalPsnr)},
            {"final_ssim", e.finalSsim},
            {"final_flip", e.finalFlip}};
}

}  // namespace bodhi::accuracy
