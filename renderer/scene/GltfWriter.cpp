#include "renderer/scene/GltfWriter.h"

#include <tiny_gltf.h>

#include <map>
#include <utility>

#include <stb/stb_image_write.h>

namespace bodhi::scene {
namespace {

int addView(tinygltf::Model& m, const void* data, std::size_t bytes, int target) {
    auto& buf = m.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = buf.size();
    bv.byteLength = bytes;
    bv.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    m.bufferViews.push_back(bv);
    return int(m.bufferViews.size() - 1);
}

template <typename T>
int addAccessor(tinygltf::Model& m, const std::vector<T>& data, int compType, int type, int target,
                std::vector<double> mn = {}, std::vector<double> mx = {}) {
    tinygltf::Accessor a;
    a.bufferView = addView(m, data.data(), data.size() * sizeof(T), target);
    a.componentType = compType;
    a.type = type;
    // Every component written here is 4 bytes (float or uint32).
    a.count = data.size() * sizeof(T) /
              (4 * std::size_t(tinygltf::GetNumComponentsInType(static_cast<uint32_t>(type))));
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    m.accessors.push_back(a);
    return int(m.accessors.size() - 1);
}

/// The glTF sampler of `smp`, added to the model's samplers unless an equal one is there.
int addSampler(tinygltf::Model& m, const Sampler& smp) {
    auto wrap = [](Sampler::Wrap w) {
        return w == Sampler::Wrap::ClampToEdge      ? TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE
               : w == Sampler::Wrap::MirroredRepeat ? TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT
                                                    : TINYGLTF_TEXTURE_WRAP_REPEAT;
    };
    using F = Sampler::Filter;
    tinygltf::Sampler g;
    g.wrapS = wrap(smp.wrapS);
    g.wrapT = wrap(smp.wrapT);
    g.magFilter =
        smp.mag == F::Nearest ? TINYGLTF_TEXTURE_FILTER_NEAREST : TINYGLTF_TEXTURE_FILTER_LINEAR;
    if (!smp.mipmaps)
        g.minFilter = smp.min == F::Nearest ? TINYGLTF_TEXTURE_FILTER_NEAREST
                                            : TINYGLTF_TEXTURE_FILTER_LINEAR;
    else if (smp.min == F::Nearest)
        g.minFilter = smp.mip == F::Nearest ? TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST
                                            : TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR;
    else
        g.minFilter = smp.mip == F::Nearest ? TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST
                                            : TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    for (std::size_t i = 0; i < m.samplers.size(); ++i) {
        const auto& o = m.samplers[i];
        if (o.wrapS == g.wrapS && o.wrapT == g.wrapT && o.minFilter == g.minFilter &&
            o.magFilter == g.magFilter)
            return int(i);
    }
    m.samplers.push_back(g);
    return int(m.samplers.size() - 1);
}

int addTexture(tinygltf::Model& m, const Image& img, int sampler) {
    std::vector<unsigned char> png;
    auto sink = [](void* ctx, void* data, int size) {
        auto* v = static_cast<std::vector<unsigned char>*>(ctx);
        v->insert(v->end(), static_cast<unsigned char*>(data), static_cast<unsigned char*>(data) + size);
    };
    stbi_write_png_to_func(sink, &png, img.width, img.height, 4, img.rgba8.data(), img.width * 4);
    tinygltf::Image gi;
    gi.mimeType = "image/png";
    gi.bufferView = addView(m, png.data(), png.size(), 0);
    m.images.push_back(gi);
    tinygltf::Texture t;
    t.source = int(m.images.size() - 1);
    t.sampler = sampler;
    m.textures.push_back(t);
    return int(m.textures.size() - 1);
}

}  // namespace

void saveGltf(const Scene& scene, const std::string& path) {
    tinygltf::Model m;
    m.asset.version = "2.0";
    m.asset.generator = "bodhi";
    m.buffers.resize(1);
    m.scenes.resize(1);
    m.defaultScene = 0;
    // One glTF texture per (image, sampler) pair.
    std::map<std::pair<int, int>, int> texOf;
    auto texture = [&](int image, const Sampler& smp) {
        if (image < 0) return -1;
        const int sampler = addSampler(m, smp);
        auto [it, added] = texOf.try_emplace({image, sampler}, -1);
        if (added) it->second = addTexture(m, scene.images[image], sampler);
        return it->second;
    };
    bool usesTransform = false;
    // A texture reference with its KHR_texture_transform (written only when not the identity).
    auto textureInfo = [&](auto& info, int image, const UvTransform& t, const Sampler& smp) {
        info.index = texture(image, smp);
        info.texCoord = t.texCoord;
        if (info.index < 0 || t.identity()) return;
        usesTransform = true;
        tinygltf::Value::Object x{
            {"offset",
             tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(double(t.offset.x)),
                                                    tinygltf::Value(double(t.offset.y))})},
            {"scale", tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(double(t.scale.x)),
                                                             tinygltf::Value(double(t.scale.y))})},
            {"rotation", tinygltf::Value(double(t.rotation))}};
        info.extensions["KHR_texture_transform"] = tinygltf::Value(x);
    };
    for (const auto& mat : scene.materials) {
        tinygltf::Material gm;
        gm.name = mat.name;
        auto& pbr = gm.pbrMetallicRoughness;
        pbr.baseColorFactor = {mat.baseColor.r, mat.baseColor.g, mat.baseColor.b, mat.baseColor.a};
        pbr.metallicFactor = mat.metallic;
        pbr.roughnessFactor = mat.roughness;
        textureInfo(pbr.baseColorTexture, mat.albedoImage, mat.albedoUv, mat.albedoSampler);
        textureInfo(pbr.metallicRoughnessTexture, mat.metallicRoughnessImage,
                    mat.metallicRoughnessUv, mat.metallicRoughnessSampler);
        textureInfo(gm.normalTexture, mat.normalImage, mat.normalUv, mat.normalSampler);
        gm.normalTexture.scale = mat.normalScale;
        textureInfo(gm.occlusionTexture, mat.occlusionImage, mat.occlusionUv, mat.occlusionSampler);
        gm.occlusionTexture.strength = mat.occlusionStrength;
        textureInfo(gm.emissiveTexture, mat.emissiveImage, mat.emissiveUv, mat.emissiveSampler);
        gm.emissiveFactor = {mat.emissive.r, mat.emissive.g, mat.emissive.b};
        gm.alphaMode = mat.alphaMode == AlphaMode::Mask    ? "MASK"
                       : mat.alphaMode == AlphaMode::Blend ? "BLEND"
                                                           : "OPAQUE";
        gm.alphaCutoff = mat.alphaCutoff;
        gm.doubleSided = mat.doubleSided;
        // Bodhi's own materials (roughness as the GGX alpha itself, height map) carry extras; a
        // plain glTF material (perceptual roughness) has none, so it loads back as one.
        if (!mat.perceptualRoughness) {
            tinygltf::Value::Object extras{
                {"bodhi_uv_scale", tinygltf::Value(double(mat.uvScale))},
                {"bodhi_height_to_roughness", tinygltf::Value(double(mat.heightToRoughness))}};
            if (mat.heightImage >= 0)
                extras["bodhi_height_texture"] =
                    tinygltf::Value(texture(mat.heightImage, mat.heightSampler));
            gm.extras = tinygltf::Value(extras);
        }
        m.materials.push_back(gm);
    }
    if (usesTransform) m.extensionsUsed.push_back("KHR_texture_transform");
    for (std::size_t mi = 0; mi < scene.meshes.size(); ++mi) {
        const Mesh& mesh = scene.meshes[mi];
        // Re-index the mesh's vertices compactly so each primitive owns its attributes.
        std::vector<std::uint32_t> remap(scene.vertices.size(), UINT32_MAX), idx;
        std::vector<glm::vec3> pos, nrm;
        std::vector<glm::vec2> uv;
        std::vector<glm::vec4> col;
        const bool hasColors =
            scene.colors.size() == scene.vertices.size() && !scene.colors.empty();
        glm::vec3 lo(1e30f), hi(-1e30f);
        for (std::uint32_t i = 0; i < mesh.indexCount; ++i) {
            std::uint32_t v = scene.indices[mesh.firstIndex + i];
            if (remap[v] == UINT32_MAX) {
                remap[v] = std::uint32_t(pos.size());
                pos.push_back(scene.vertices[v].position);
                nrm.push_back(scene.vertices[v].normal);
                uv.push_back(scene.vertices[v].uv);
                if (hasColors) col.push_back(scene.colors[v]);
                lo = glm::min(lo, pos.back());
                hi = glm::max(hi, pos.back());
            }
            idx.push_back(remap[v]);
        }
        tinygltf::Primitive p;
        p.mode = TINYGLTF_MODE_TRIANGLES;
        p.material = mesh.material;
        p.attributes["POSITION"] = addAccessor(m, pos, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                               TINYGLTF_TARGET_ARRAY_BUFFER, {lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z});
        p.attributes["NORMAL"] = addAccessor(m, nrm, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                             TINYGLTF_TARGET_ARRAY_BUFFER);
        p.attributes["TEXCOORD_0"] = addAccessor(m, uv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2,
                                                 TINYGLTF_TARGET_ARRAY_BUFFER);
        if (hasColors)
            p.attributes["COLOR_0"] = addAccessor(m, col, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                  TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
        p.indices = addAccessor(m, idx, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        tinygltf::Mesh gmesh;
        gmesh.name = "mesh" + std::to_string(mi);
        gmesh.primitives.push_back(p);
        m.meshes.push_back(gmesh);
        tinygltf::Node node;
        node.name = gmesh.name;
        node.mesh = int(m.meshes.size() - 1);
        m.nodes.push_back(node);
        m.scenes[0].nodes.push_back(int(m.nodes.size() - 1));
    }
    bool binary = path.size() > 4 && path.substr(path.size() - 4) == ".glb";
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToFile(&m, path, true, true, !binary, binary))
        throw SceneError(path + ": cannot write glTF");
}

void addMesh(Scene& scene, const std::string& name, const std::vector<glm::vec3>& positions,
             const std::vector<std::uint32_t>& indices, const Material& material) {
    Mesh mesh;
    mesh.firstIndex = std::uint32_t(scene.indices.size());
    mesh.indexCount = std::uint32_t(indices.size());
    mesh.material = int(scene.materials.size());
    Material m = material;
    if (m.name.empty()) m.name = name;
    scene.materials.push_back(m);
    std::vector<Vertex> verts(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
        verts[i].position = positions[i];
        scene.bounds.add(positions[i]);
    }
    generateNormals(verts, indices);
    auto base = std::uint32_t(scene.vertices.size());
    scene.vertices.insert(scene.vertices.end(), verts.begin(), verts.end());
    for (auto i : indices) scene.indices.push_back(base + i);
    scene.meshes.push_back(mesh);
}

}  // namespace bodhi::scene
