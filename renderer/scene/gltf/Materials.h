#pragma once
// glTF images, textures, samplers and materials as scene::Image and scene::Material: texture and
// sampler references checked, factors clamped to their ranges (non-finite ones replaced by the
// glTF default), KHR_texture_transform, KHR_materials_emissive_strength and Bodhi's own extras
// (bodhi_height_texture, bodhi_uv_scale, bodhi_height_to_roughness).
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "renderer/scene/Scene.h"

namespace bodhi::scene::gltf {

/// The model's images (already RGBA8, decoded by the sandbox's image loader), all linear until a
/// material reads one as colour; refuses one without pixels or in another layout.
std::vector<Image> loadImages(const tinygltf::Model& model, const std::string& path);

/// Material `index` of the model; marks the images it reads as colour (albedo, emissive) sRGB.
Material loadMaterial(const tinygltf::Model& model, std::size_t index, const std::string& path,
                      std::vector<Image>& images);

/// The image index texture `texture` reads (-1 for none); `el` names the reference in messages.
int textureImage(const tinygltf::Model& m, int texture, const std::string& path,
                 const std::string& el);

/// The sampler of texture `texture` (the default for none): glTF's numeric GL enums, any other
/// value refused.
Sampler textureSampler(const tinygltf::Model& m, int texture, const std::string& path);

/// KHR_texture_transform of a texture reference (the identity if absent or not finite).
UvTransform uvTransform(const tinygltf::ExtensionMap& ext, int texCoord);

/// `v` clamped to [0, 1], or `fallback` if it is not finite.
float clamp01(double v, double fallback);

}  // namespace bodhi::scene::gltf
