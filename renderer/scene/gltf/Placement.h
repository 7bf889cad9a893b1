#pragma once
// The decoded meshes placed at their instances, in two passes: the drawn bounds first, in double
// (a scene too small, too large, degenerate or non-finite is refused; one far from its origin is
// re-centred for float precision), then every instance's vertices in scene space, with mirrored
// winding flipped, flat normals where the file has none and unusable normals and tangents repaired.
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/scene/Scene.h"
#include "renderer/scene/gltf/NodeTree.h"
#include "renderer/scene/gltf/Primitives.h"

namespace bodhi::scene::gltf {

/// Pass 1: the scene's origin (zero unless re-centred); refuses a scene with no triangles or
/// drawn bounds outside kMinSceneSize..kMaxSceneSize.
glm::dvec3 drawnOrigin(const std::string& path, const tinygltf::Model& model,
                       const std::vector<Instance>& instances, DecodedMeshes& meshes);

/// Pass 2: every instance's primitives appended to `scene` (vertices relative to scene.origin,
/// indices, one Mesh per non-empty primitive, COLOR_0 once any primitive has it, bounds).
void placeInstances(const tinygltf::Model& model, const std::vector<Instance>& instances,
                    DecodedMeshes& meshes, Scene& scene);

}  // namespace bodhi::scene::gltf
