#pragma once
// CPU-side scene: world-space triangles (node transforms already applied), materials and their
// images. Produced by loadGltf(), uploaded by SceneGpu. No GL here, so loading is testable anywhere.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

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

struct Material {
    std::string name;
    glm::vec4 baseColor{0.8f, 0.8f, 0.8f, 1.0f};
    float roughness = 0.5f;
    float f0 = 0.04f;               // dielectric reflectance at normal incidence
    float heightToRoughness = 0.0;  // how much the height/cavity map roughens (0..1)
    float uvScale = 1.0f;
    int albedoImage = -1;  // indices into Scene::images, -1 = none
    int normalImage = -1;
    int heightImage = -1;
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

struct Scene {
    std::string name;
    std::string sourcePath;
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;
    std::vector<Mesh> meshes;
    std::vector<Material> materials;
    std::vector<Image> images;
    Bounds bounds;
    std::size_t triangleCount() const { return indices.size() / 3; }
};

/// Loads a glTF 2.0 file (.gltf or .glb). Throws SceneError naming the file and the problem for
/// malformed or unsupported input: Draco, out-of-range indices, non-finite positions, external URIs
/// outside the scene's folder, missing buffers. Missing normals/tangents are generated; bad normals
/// are repaired; a missing texture falls back to the material's factors.
Scene loadGltf(const std::string& path);

/// Fills per-vertex tangents from UVs (Lengyel's method); vertices without usable UVs get any
/// tangent orthogonal to the normal.
void generateTangents(std::vector<Vertex>& vertices, const std::vector<std::uint32_t>& indices);
/// Area-weighted smooth vertex normals.
void generateNormals(std::vector<Vertex>& vertices, const std::vector<std::uint32_t>& indices);

}  // namespace bodhi::scene
