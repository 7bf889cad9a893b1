#pragma once
// What a scene file may cost the server: the loader refuses anything past these before spending
// the memory or time. Defined once here; `bodhi render` / `bodhi serve` flags, their --help,
// /api/v1/info and PROTOCOL.md all derive from kSceneLimitFields.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace bodhi::core {

struct SceneLimits {
    std::uint64_t fileBytes = 256ull << 20;  ///< the file plus every buffer and image it reads
    std::uint64_t triangles = 10'000'000;    ///< after instancing and strip/fan conversion
    std::uint64_t nodeInstances = 100'000;   ///< nodes visited while expanding the node tree
    std::uint64_t imagePixels =
        8192ull * 8192;  ///< width x height of one image (header, pre-decode)
    std::uint64_t texturePixels = 256ull << 20;  ///< all images together
};

struct SceneLimitField {
    std::string_view key;   ///< JSON key in /api/v1/info "scene_limits"
    std::string_view flag;  ///< command-line flag
    std::string_view help;
    std::uint64_t SceneLimits::*member;
};

inline constexpr std::array<SceneLimitField, 5> kSceneLimitFields{{
    {"max_file_bytes", "--max-scene-bytes", "bytes a scene may read (file + buffers + images)",
     &SceneLimits::fileBytes},
    {"max_triangles", "--max-triangles", "triangles after instancing", &SceneLimits::triangles},
    {"max_node_instances", "--max-node-instances", "node instances when expanding the tree",
     &SceneLimits::nodeInstances},
    {"max_image_pixels", "--max-image-pixels", "pixels of one texture image",
     &SceneLimits::imagePixels},
    {"max_texture_pixels", "--max-texture-pixels", "pixels of all texture images together",
     &SceneLimits::texturePixels},
}};

/// The field whose flag is `flag`, or nullptr.
inline const SceneLimitField* findSceneLimitFlag(std::string_view flag) {
    for (const auto& f : kSceneLimitFields)
        if (f.flag == flag) return &f;
    return nullptr;
}

/// Sets the field from a decimal value in [1, 2^62]; false when `value` is not one.
bool setSceneLimit(SceneLimits& limits, const SceneLimitField& field, std::string_view value);

/// "  --max-triangles N   triangles after instancing (10000000)\n" for each field.
std::string sceneLimitsHelp();

}  // namespace bodhi::core
