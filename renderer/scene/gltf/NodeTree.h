#pragma once
// The node tree of a glTF scene expanded into instances (a node and its world transform), with a
// budget: every visit counts against SceneLimits::nodeInstances before it expands, and each
// instance's triangles and vertices (counted from accessor counts, nothing decoded yet) against
// SceneLimits::triangles. Cycles, missing nodes or meshes and nesting deeper than kMaxDepth are
// refused.
#include <string>
#include <vector>

#include <tiny_gltf.h>
#include <glm/glm.hpp>

#include "core/SceneLimits.h"

namespace bodhi::scene::gltf {

/// Node nesting; deeper is refused (the recursion stays shallow).
constexpr int kMaxDepth = 256;

struct Instance {
    int node;
    glm::dmat4 world;
};

/// The local transform of node `n`: its matrix, or translation * rotation * scale.
glm::dmat4 nodeMatrix(const tinygltf::Node& n);

/// The instances the model's default scene draws (scene 0 without a default; without scenes, the
/// roots: nodes nobody parents), in visiting order.
std::vector<Instance> expandNodes(const tinygltf::Model& model, const std::string& path,
                                  const core::SceneLimits& limits);

}  // namespace bodhi::scene::gltf
