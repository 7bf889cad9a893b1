#pragma once
// How the glTF loader refuses a file: one SceneError line, "<path>: <what>", and for a SceneLimits
// bound the value, the limit and the flag that raises it.
#include <cstdint>
#include <string>

#include "core/SceneLimits.h"
#include "renderer/scene/Scene.h"

namespace bodhi::scene::gltf {

[[noreturn]] inline void fail(const std::string& path, const std::string& what) {
    throw SceneError(path + ": " + what);
}

/// The command-line flag that raises a SceneLimits member ("" for none).
inline std::string limitFlag(std::uint64_t core::SceneLimits::*member) {
    for (const auto& f : core::kSceneLimitFields)
        if (f.member == member) return std::string(f.flag);
    return {};
}

[[noreturn]] inline void overLimit(const std::string& path, const std::string& what,
                                   std::uint64_t value, std::uint64_t limit,
                                   std::uint64_t core::SceneLimits::*member) {
    fail(path, what + " " + std::to_string(value) + ", over the limit of " + std::to_string(limit) +
                   " (raise it with " + limitFlag(member) + ")");
}

/// a + b, or the largest value where that would wrap (a wrapped sum could pass a limit).
inline std::uint64_t saturatingAdd(std::uint64_t a, std::uint64_t b) {
    std::uint64_t sum = 0;
    return __builtin_add_overflow(a, b, &sum) ? ~std::uint64_t(0) : sum;
}

}  // namespace bodhi::scene::gltf
