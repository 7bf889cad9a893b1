#pragma once
// JSON shapes of the accuracy results, shared by the sweep files and the auto-quality file.
// Internal to accuracy/ (nlohmann_json is a private dependency).
#include <cmath>

#include <nlohmann/json.hpp>

#include "accuracy/Evaluation.h"

namespace bodhi::accuracy {

inline nlohmann::json finiteOrNull(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

inline nlohmann::json toJson(const protocol::Quality& q) {
    return {{"shadowMapSize", q.shadowMapSize},
            {"poissonTaps", q.poissonTaps},
            {"bleedReduction", q.bleedReduction},
            {"ssaoSamples", q.ssaoSamples},
            {"ssaoRadius", q.ssaoRadius},
            {"ssaoBlurTaps", q.ssaoBlurTaps},
            {"ssaoMethod", protocol::kSsaoMethodNames[int(q.ssaoMethod)]}};
}

inline nlohmann::json toJson(const TermErrors& e) {
    return {{"shadowMae", e.shadowMae},
            {"shadowLitButDark", e.shadowLitButDark},
            {"shadowDarkButLit", e.shadowDarkButLit},
            {"aoMae", e.aoMae},
            {"aoRmse", e.aoRmse},
            {"diffuseRelMae", finiteOrNull(e.diffuseRelMae)},
            {"finalPsnr", finiteOrNull(e.finalPsnr)},
            {"finalSsim", e.finalSsim}};
}

}  // namespace bodhi::accuracy
