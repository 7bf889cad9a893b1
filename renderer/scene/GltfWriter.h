#pragma once
// The inverse of loadGltf(): writes a scene::Scene as glTF 2.0 (.glb, or .gltf with embedded
// buffers), so every tool that makes a scene (the default-scene builder, the accuracy stress
// scenes, the tests) builds the same CPU type the renderer loads and shares one writer.
#include <string>

#include "renderer/scene/Scene.h"

namespace bodhi::scene {

/// One mesh per Scene::Mesh (positions, normals, UVs, COLOR_0; tangents are regenerated on
/// load), one material per Scene::Material (the glTF metallic-roughness fields, alpha mode,
/// doubleSided, KHR_texture_transform; Bodhi's height/uv-scale extras unless the material has
/// perceptual (glTF) roughness), images as PNG. The
/// binary form is chosen by the extension (.glb). Throws SceneError naming the path.
void saveGltf(const Scene& scene, const std::string& path);

/// Appends a mesh of `positions` / `indices` (normals generated, UVs zero) with its own material.
void addMesh(Scene& scene, const std::string& name, const std::vector<glm::vec3>& positions,
             const std::vector<std::uint32_t>& indices, const Material& material);

}  // namespace bodhi::scene
