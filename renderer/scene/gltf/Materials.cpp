// glTF images, textures, samplers and materials (Materials.h).
#include "renderer/scene/gltf/Materials.h"

#include <algorithm>
#include <cmath>

#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {
namespace {

double num(const tinygltf::Value& v, double fallback) {
    return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
}

using F = Sampler::Filter;

Sampler::Wrap wrapMode(int v, const std::string& el, const char* field, const std::string& path) {
    switch (v) {
        case TINYGLTF_TEXTURE_WRAP_REPEAT:
            return Sampler::Wrap::Repeat;
        case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
            return Sampler::Wrap::ClampToEdge;
        case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
            return Sampler::Wrap::MirroredRepeat;
    }
    fail(path, el + "." + field + " " + std::to_string(v) +
                   " is not 10497 (REPEAT), 33071 (CLAMP_TO_EDGE) or 33648 (MIRRORED_REPEAT)");
}

void magnify(int filter, const std::string& el, const std::string& path, Sampler& out) {
    switch (filter) {
        case -1:
            break;  // undefined: the default
        case TINYGLTF_TEXTURE_FILTER_NEAREST:
            out.mag = F::Nearest;
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR:
            out.mag = F::Linear;
            break;
        default:
            fail(path, el + ".magFilter " + std::to_string(filter) +
                           " is not 9728 (NEAREST) or 9729 (LINEAR)");
    }
}

void minify(int filter, const std::string& el, const std::string& path, Sampler& out) {
    auto set = [&](F min, bool mipmaps, F mip) {
        out.min = min;
        out.mipmaps = mipmaps;
        out.mip = mip;
    };
    switch (filter) {
        case -1:
            break;
        case TINYGLTF_TEXTURE_FILTER_NEAREST:
            set(F::Nearest, false, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR:
            set(F::Linear, false, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST:
            set(F::Nearest, true, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST:
            set(F::Linear, true, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR:
            set(F::Nearest, true, F::Linear);
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR:
            set(F::Linear, true, F::Linear);
            break;
        default:
            fail(path, el + ".minFilter " + std::to_string(filter) +
                           " is not a glTF minification filter (9728, 9729, 9984-9987)");
    }
}

// One texture reference: its image (checked first), transform and sampler.
template <class Info>
void textureRef(const tinygltf::Model& model, const Info& info, const std::string& path,
                const std::string& el, int& image, UvTransform& uv, Sampler& sampler) {
    image = textureImage(model, info.index, path, el);
    uv = uvTransform(info.extensions, info.texCoord);
    sampler = textureSampler(model, info.index, path);
}

// The factors of the emissive term, times KHR_materials_emissive_strength (clamped to 1e4).
glm::vec3 emissiveOf(const tinygltf::Material& mat) {
    glm::vec3 emissive(0.0f);
    float strength = 1.0f;
    if (auto e = mat.extensions.find("KHR_materials_emissive_strength");
        e != mat.extensions.end() && e->second.Has("emissiveStrength"))
        strength = float(std::clamp(num(e->second.Get("emissiveStrength"), 1.0), 0.0, 1e4));
    if (mat.emissiveFactor.size() == 3)
        for (int k = 0; k < 3; ++k)
            emissive[k] = std::isfinite(mat.emissiveFactor[k])
                              ? float(std::clamp(mat.emissiveFactor[k], 0.0, 1.0)) * strength
                              : 0.0f;
    return emissive;
}

// Bodhi's own material extras: a height/cavity texture, a UV scale and how much the height map
// roughens; their presence also marks the roughness as Bodhi's slope, not glTF's perceptual one.
void bodhiExtras(const tinygltf::Model& model, const tinygltf::Material& mat,
                 const std::string& path, const std::string& el, Material& out) {
    if (mat.extras.Has("bodhi_height_texture")) {
        const int tex = mat.extras.Get("bodhi_height_texture").GetNumberAsInt();
        out.heightImage = textureImage(model, tex, path, el + ".extras.bodhi_height_texture");
        out.heightSampler = textureSampler(model, tex, path);
    }
    if (mat.extras.Has("bodhi_uv_scale"))
        out.uvScale = static_cast<float>(num(mat.extras.Get("bodhi_uv_scale"), 1.0));
    if (mat.extras.Has("bodhi_height_to_roughness"))
        out.heightToRoughness = clamp01(num(mat.extras.Get("bodhi_height_to_roughness"), 0.0), 0.0);
    if (!std::isfinite(out.uvScale) || out.uvScale <= 0) out.uvScale = 1.0f;
    out.perceptualRoughness = !mat.extras.Has("bodhi_uv_scale");
}

}  // namespace

int textureImage(const tinygltf::Model& m, int texture, const std::string& path,
                 const std::string& el) {
    if (texture < 0) return -1;
    if (texture >= int(m.textures.size()))
        fail(path, el + ": texture " + std::to_string(texture) + " does not exist");
    int src = m.textures[texture].source;
    if (src < 0 || src >= int(m.images.size()))
        fail(path, "textures[" + std::to_string(texture) + "]: image " + std::to_string(src) +
                       " does not exist");
    return src;
}

Sampler textureSampler(const tinygltf::Model& m, int texture, const std::string& path) {
    Sampler out;
    if (texture < 0) return out;
    const int index = m.textures[texture].sampler;
    if (index < 0) return out;
    const std::string el = "samplers[" + std::to_string(index) + "]";
    if (index >= int(m.samplers.size()))
        fail(path, el + " (named by textures[" + std::to_string(texture) + "]) does not exist");
    const tinygltf::Sampler& smp = m.samplers[index];
    out.wrapS = wrapMode(smp.wrapS, el, "wrapS", path);
    out.wrapT = wrapMode(smp.wrapT, el, "wrapT", path);
    magnify(smp.magFilter, el, path, out);
    minify(smp.minFilter, el, path, out);
    return out;
}

UvTransform uvTransform(const tinygltf::ExtensionMap& ext, int texCoord) {
    UvTransform t;
    t.texCoord = texCoord;
    auto it = ext.find("KHR_texture_transform");
    if (it == ext.end() || !it->second.IsObject()) return t;
    const auto& v = it->second;
    auto vec2 = [&](const char* key, glm::vec2& out) {
        if (v.Has(key) && v.Get(key).IsArray() && v.Get(key).ArrayLen() == 2)
            out = glm::vec2(num(v.Get(key).Get(0), out.x), num(v.Get(key).Get(1), out.y));
    };
    vec2("offset", t.offset);
    vec2("scale", t.scale);
    if (v.Has("rotation")) t.rotation = static_cast<float>(num(v.Get("rotation"), 0));
    if (v.Has("texCoord")) t.texCoord = static_cast<int>(num(v.Get("texCoord"), texCoord));
    if (!std::isfinite(t.offset.x) || !std::isfinite(t.offset.y) || !std::isfinite(t.scale.x) ||
        !std::isfinite(t.scale.y) || !std::isfinite(t.rotation))
        t = UvTransform{};
    return t;
}

float clamp01(double v, double fallback) {
    return std::isfinite(v) ? float(std::clamp(v, 0.0, 1.0)) : float(fallback);
}

std::vector<Image> loadImages(const tinygltf::Model& model, const std::string& path) {
    std::vector<Image> images;
    for (std::size_t i = 0; i < model.images.size(); ++i) {
        const auto& img = model.images[i];
        const std::string el = "images[" + std::to_string(i) + "]";
        if (img.width <= 0 || img.height <= 0 || img.image.empty())
            fail(path, el + " ('" + img.name + img.uri + "') has no pixel data");
        if (img.bits != 8 || img.component != 4 ||
            img.image.size() != std::size_t(img.width) * std::size_t(img.height) * 4)
            fail(path, el + " has an unexpected pixel layout");
        images.push_back({img.width, img.height, img.image, false});
    }
    return images;
}

Material loadMaterial(const tinygltf::Model& model, std::size_t i, const std::string& path,
                      std::vector<Image>& images) {
    const auto& mat = model.materials[i];
    const std::string el = "materials[" + std::to_string(i) + "]";
    Material out;
    out.name = mat.name;
    const auto& pbr = mat.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4) {
        glm::dvec4 c(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2],
                     pbr.baseColorFactor[3]);
        for (int k = 0; k < 4; ++k) out.baseColor[k] = clamp01(c[k], 1.0);
    } else {
        out.baseColor = glm::vec4(1.0f);
    }
    out.roughness = clamp01(pbr.roughnessFactor, 1.0);
    out.metallic = clamp01(pbr.metallicFactor, 1.0);
    textureRef(model, pbr.baseColorTexture, path, el + ".baseColorTexture", out.albedoImage,
               out.albedoUv, out.albedoSampler);
    textureRef(model, pbr.metallicRoughnessTexture, path, el + ".metallicRoughnessTexture",
               out.metallicRoughnessImage, out.metallicRoughnessUv, out.metallicRoughnessSampler);
    textureRef(model, mat.normalTexture, path, el + ".normalTexture", out.normalImage, out.normalUv,
               out.normalSampler);
    out.normalScale =
        std::isfinite(mat.normalTexture.scale) ? float(mat.normalTexture.scale) : 1.0f;
    textureRef(model, mat.occlusionTexture, path, el + ".occlusionTexture", out.occlusionImage,
               out.occlusionUv, out.occlusionSampler);
    out.occlusionStrength = clamp01(mat.occlusionTexture.strength, 1.0);
    textureRef(model, mat.emissiveTexture, path, el + ".emissiveTexture", out.emissiveImage,
               out.emissiveUv, out.emissiveSampler);
    out.emissive = emissiveOf(mat);
    if (mat.alphaMode == "MASK")
        out.alphaMode = AlphaMode::Mask;
    else if (mat.alphaMode == "BLEND")
        out.alphaMode = AlphaMode::Blend;
    else if (mat.alphaMode != "OPAQUE" && !mat.alphaMode.empty())
        fail(path, el + ".alphaMode '" + mat.alphaMode + "' is not OPAQUE, MASK or BLEND");
    out.alphaCutoff = std::isfinite(mat.alphaCutoff) ? float(std::max(mat.alphaCutoff, 0.0)) : 0.5f;
    out.doubleSided = mat.doubleSided;
    if (out.albedoImage >= 0) images[out.albedoImage].srgb = true;
    if (out.emissiveImage >= 0) images[out.emissiveImage].srgb = true;
    bodhiExtras(model, mat, path, el, out);
    return out;
}

}  // namespace bodhi::scene::gltf

namespace bodhi::scene {

glm::mat3 UvTransform::matrix() const {
    const float c = std::cos(rotation), s = std::sin(rotation);
    // Column-major: T * R * S, with the extension's rotation sign convention.
    glm::mat3 T(1, 0, 0, 0, 1, 0, offset.x, offset.y, 1);
    glm::mat3 R(c, -s, 0, s, c, 0, 0, 0, 1);
    glm::mat3 S(scale.x, 0, 0, 0, scale.y, 0, 0, 0, 1);
    return T * R * S;
}

}  // namespace bodhi::scene
