#pragma once
// CPU-side scene: world-space triangles (node transforms already applied), materials and their
// images. Produced by loadGltf(), uploaded by SceneGpu. No GL here, so loading is testable
// anywhere.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/SceneLimits.h"

namespace bodhi::scene {

struct SceneError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Vertex {
    glm::vec3 position;
    glm::vec3 normal;
    glm::vec2 uv;
    glm::vec4 tangent;  // xyz, w = handedness
};
static_assert(sizeof(Vertex) == 48);

struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba8;
    bool srgb = false;  // colour data (albedo) vs. linear data (normals, height)
};

/// KHR_texture_transform of one texture reference: uv' = offset + R(rotation) * (scale * uv).
struct UvTransform {
    glm::vec2 offset{0.0f};
    glm::vec2 scale{1.0f};
    float rotation = 0.0f;  // radians, counter-clockwise in uv space
    int texCoord = 0;       // which TEXCOORD_n the texture reads (only 0 is loaded today)
    /// The 3x3 matrix the shader multiplies (uv, 1) by, as in the extension's specification.
    glm::mat3 matrix() const;
    bool identity() const {
        return offset == glm::vec2(0) && scale == glm::vec2(1) && rotation == 0;
    }
};

/// How a texture reference reads its image: glTF `samplers[]` (wrap S/T, filters). The default
/// is what a sampler-less glTF texture gets: repeat, trilinear (anisotropic where enabled).
struct Sampler {
    enum class Wrap { Repeat, ClampToEdge, MirroredRepeat };
    enum class Filter { Nearest, Linear };
    Wrap wrapS = Wrap::Repeat, wrapT = Wrap::Repeat;
    Filter mag = Filter::Linear;
    Filter min = Filter::Linear;       // within a mip level
    bool mipmaps = true;               // minification reads the mip chain
    Filter mip = Filter::Linear;       // between mip levels (when mipmaps)
    bool operator==(const Sampler&) const = default;
};

enum class AlphaMode { Opaque, Mask, Blend };

/// glTF 2.0 metallic-roughness parameters, plus Bodhi's height-map roughness (extras).
struct Material {
    std::string name;
    glm::vec4 baseColor{0.8f, 0.8f, 0.8f, 1.0f};
    float roughness = 0.5f;
    float metallic = 0.0f;
    float f0 = 0.04f;               // dielectric reflectance at normal incidence
    float heightToRoughness = 0.0;  // how much the height/cavity map roughens (0..1)
    float uvScale = 1.0f;
    int albedoImage = -1;  // indices into Scene::images, -1 = none
    int normalImage = -1;
    int heightImage = -1;
    int metallicRoughnessImage = -1;  // glTF: roughness in G, metallic in B (linear)
    int occlusionImage = -1;          // glTF: occlusion in R (linear)
    int emissiveImage = -1;           // sRGB
    // The sampler each of those texture references reads with.
    Sampler albedoSampler, normalSampler, heightSampler, metallicRoughnessSampler,
        occlusionSampler, emissiveSampler;
    float normalScale = 1.0f;
    float occlusionStrength = 1.0f;
    glm::vec3 emissive{0.0f};  // emissiveFactor (x KHR_materials_emissive_strength)
    AlphaMode alphaMode = AlphaMode::Opaque;
    float alphaCutoff = 0.5f;
    bool doubleSided = true;  // Bodhi's own scenes draw both faces; glTF files say what they want
    /// glTF's perceptual roughness (the shader squares it into the GGX alpha); false for Bodhi's
    /// own materials (bodhi_* extras), whose roughness is the alpha itself.
    bool perceptualRoughness = false;
    UvTransform albedoUv, normalUv, metallicRoughnessUv, occlusionUv, emissiveUv;
};

/// One level of detail of a mesh: its own index range in Scene::indices.
struct MeshLod {
    std::uint32_t firstIndex = 0;
    std::uint32_t indexCount = 0;
    float error = 0.0f;  ///< simplification error in scene units (0 for the mesh itself)
};

struct Mesh {
    std::uint32_t firstIndex = 0;
    std::uint32_t indexCount = 0;
    int material = 0;
    /// Levels of detail from buildLods() (Lod.h): [0] is the mesh itself, then coarser ones.
    std::vector<MeshLod> lods;
};

struct Bounds {
    glm::vec3 min{1e30f};
    glm::vec3 max{-1e30f};
    void add(glm::vec3 p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    glm::vec3 center() const { return (min + max) * 0.5f; }
    float radius() const { return glm::length(max - min) * 0.5f; }
    bool valid() const { return min.x <= max.x; }
};

/// Sizes (largest bounds extent, in scene units) the loader accepts: smaller or larger scenes are
/// refused with a message, as depth precision and the framing maths would not hold.
constexpr float kMinSceneSize = 1e-4f;
constexpr float kMaxSceneSize = 1e6f;
/// A scene farther from the origin than this many times its size is re-centred (Scene::origin)
/// so float positions keep their precision.
constexpr double kRecentreRatio = 1e3;

struct Scene {
    std::string name;
    std::string sourcePath;
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;
    std::vector<Mesh> meshes;
    std::vector<Material> materials;
    std::vector<Image> images;
    /// COLOR_0 per vertex (linear RGBA), parallel to `vertices`; empty when no primitive has it
    /// (vertices of primitives without it get white).
    std::vector<glm::vec4> colors;
    Bounds bounds;  // of every drawn instance
    /// File coordinates = scene coordinates + origin (non-zero only for a scene far from the
    /// file's origin, re-centred for float precision).
    glm::dvec3 origin{0.0};
    std::size_t triangleCount() const { return indices.size() / 3; }
};

/// Loads a glTF 2.0 file (.gltf or .glb) within `limits`. Throws SceneError, one line naming the
/// file, the element (`accessors[3]`) and the rule broken, for malformed, unsupported or too
/// costly input: schema type errors, required extensions Bodhi lacks (Draco by name), accessors
/// past their buffers (checked arithmetic), out-of-range indices, non-finite positions, node
/// cycles, missing files, URIs outside the scene's folder, and every SceneLimits bound (image
/// sizes are read from headers before decoding). Triangle strips and fans become lists; sparse
/// accessors are applied; missing normals/tangents are generated and bad ones repaired.
Scene loadGltf(const std::string& path, const core::SceneLimits& limits = {});

/// The bounds the default camera frames: every drawn instance, except a backdrop (a flat mesh
/// whose footprint holds all the others, i.e. a ground plane).
Bounds focusBounds(const Scene& scene);

/// Fills per-vertex tangents from UVs (Lengyel's method); vertices without usable UVs get any
/// tangent orthogonal to the normal.
void generateTangents(std::vector<Vertex>& vertices, const std::vector<std::uint32_t>& indices);
/// Area-weighted smooth vertex normals.
void generateNormals(std::vector<Vertex>& vertices, const std::vector<std::uint32_t>& indices);

}  // namespace bodhi::scene
