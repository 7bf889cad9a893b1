#pragma once
// Mesh primitives decoded once each, in their mesh's local space, as triangle lists: attributes
// read through AccessorReader, counts matched to POSITION, indices range-checked, strips and fans
// turned into lists, positions required finite, colours clamped.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <tiny_gltf.h>
#include <glm/glm.hpp>

#include "renderer/scene/gltf/Accessors.h"

namespace bodhi::scene::gltf {

/// A primitive decoded once, in its mesh's local space, as a triangle list.
struct Decoded {
    std::vector<glm::vec3> pos, nrm;
    std::vector<glm::vec4> tan, col;
    std::vector<glm::vec2> uv;
    std::vector<std::uint32_t> idx;
    int material = 0;
};

/// Whether primitive mode `mode` (-1: the default) draws triangles: lists, strips or fans.
bool isTriangles(int mode);

/// Triangles a primitive makes from `n` indices (or vertices) in `mode` (4 lists, 5 strips, 6
/// fans).
std::uint64_t trianglesOf(int mode, std::uint64_t n);

/// Strips and fans as lists, winding kept (glTF 2.0 §3.7.2.1: strip triangle i is
/// {i, i+1+i%2, i+2-i%2}; fan triangle i is {i+1, i+2, 0}); lists as they are.
std::vector<std::uint32_t> toList(int mode, const std::vector<std::uint32_t>& in);

/// Primitive `prim` (named `el` in messages) decoded; `defaultMaterial` for one without a
/// material (indices at or past it are refused).
Decoded decodePrimitive(const AccessorReader& rd, const tinygltf::Primitive& prim,
                        const std::string& el, int defaultMaterial);

/// Each mesh's triangle primitives, decoded on first use and kept for its other instances.
class DecodedMeshes {
public:
    DecodedMeshes(const AccessorReader& rd, int defaultMaterial)
        : mRd(rd), mDefaultMaterial(defaultMaterial), mMeshes(rd.m.meshes.size()) {}
    const std::vector<Decoded>& operator()(int meshIndex);

private:
    const AccessorReader& mRd;
    int mDefaultMaterial;
    std::vector<std::optional<std::vector<Decoded>>> mMeshes;
};

/// Whether all three components are finite.
inline bool finite(glm::dvec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace bodhi::scene::gltf
