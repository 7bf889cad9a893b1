// glTF 2.0 -> scene::Scene through tinygltf, with every untrusted number checked before use.
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/scene/Scene.h"

namespace bodhi::scene {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw SceneError(path + ": " + what);
}

// File access for tinygltf: only files inside the scene's own folder may be read, so a URI such as
// "../../etc/passwd" or "/etc/shadow" is refused instead of followed.
struct Sandbox {
    fs::path root;
    std::string refused;  // the first path refused, for the error message
    bool inside(const std::string& p) const {
        std::error_code ec;
        fs::path c = fs::weakly_canonical(fs::path(p), ec);
        if (ec) return false;
        auto rel = c.lexically_relative(root);
        return !rel.empty() && *rel.begin() != "..";
    }
};

bool sandboxExists(const std::string& p, void* ud) {
    auto* s = static_cast<Sandbox*>(ud);
    if (!s->inside(p)) {
        if (s->refused.empty()) s->refused = p;
        return false;
    }
    return fs::is_regular_file(p);
}
std::string sandboxExpand(const std::string& p, void*) { return p; }
bool sandboxRead(std::vector<unsigned char>* out, std::string* err, const std::string& p, void* ud) {
    auto* s = static_cast<Sandbox*>(ud);
    if (!s->inside(p)) {
        if (err) *err += "refused to read '" + p + "': outside the scene folder\n";
        return false;
    }
    return tinygltf::ReadWholeFile(out, err, p, nullptr);
}
bool sandboxWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is not allowed while loading\n";
    return false;
}

// Reads accessor `index` as `comps` floats per element (normalised integers are converted).
std::vector<float> readFloats(const tinygltf::Model& m, int index, int comps, const std::string& path,
                              const char* what) {
    if (index < 0 || index >= static_cast<int>(m.accessors.size()))
        fail(path, std::string(what) + " accessor index out of range");
    const auto& acc = m.accessors[index];
    int n = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
    if (n != comps) fail(path, std::string(what) + " accessor has " + std::to_string(n) +
                                  " components, expected " + std::to_string(comps));
    if (acc.sparse.isSparse) fail(path, std::string(what) + ": sparse accessors are not supported");
    if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(m.bufferViews.size()))
        fail(path, std::string(what) + " accessor has no valid bufferView");
    const auto& bv = m.bufferViews[acc.bufferView];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(m.buffers.size()))
        fail(path, std::string(what) + " bufferView points to a missing buffer");
    const auto& buf = m.buffers[bv.buffer].data;
    int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType));
    if (csize <= 0) fail(path, std::string(what) + " has an invalid component type");
    std::size_t elem = std::size_t(csize) * comps;
    std::size_t stride = bv.byteStride ? bv.byteStride : elem;
    std::size_t start = bv.byteOffset + acc.byteOffset;
    if (acc.count > 0 && (start + stride * (acc.count - 1) + elem > buf.size() ||
                          acc.byteOffset + stride * (acc.count - 1) + elem > bv.byteLength))
        fail(path, std::string(what) + " accessor reads past the end of its buffer");
    std::vector<float> out(acc.count * comps);
    for (std::size_t i = 0; i < acc.count; ++i) {
        const unsigned char* p = buf.data() + start + stride * i;
        for (int c = 0; c < comps; ++c) {
            const unsigned char* q = p + std::size_t(c) * csize;
            float v = 0;
            switch (acc.componentType) {
                case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, q, 4); break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *q / 255.0f; break;
                case TINYGLTF_COMPONENT_TYPE_BYTE:
                    v = std::max(static_cast<signed char>(*q) / 127.0f, -1.0f);
                    break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                    uint16_t s;
                    std::memcpy(&s, q, 2);
                    v = s / 65535.0f;
                    break;
                }
                case TINYGLTF_COMPONENT_TYPE_SHORT: {
                    int16_t s;
                    std::memcpy(&s, q, 2);
                    v = std::max(s / 32767.0f, -1.0f);
                    break;
                }
                default: fail(path, std::string(what) + " has an unsupported component type");
            }
            out[i * comps + c] = v;
        }
    }
    return out;
}

std::vector<uint32_t> readIndices(const tinygltf::Model& m, int index, const std::string& path) {
    if (index < 0 || index >= static_cast<int>(m.accessors.size()))
        fail(path, "index accessor out of range");
    const auto& acc = m.accessors[index];
    if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(m.bufferViews.size()))
        fail(path, "index accessor has no valid bufferView");
    const auto& bv = m.bufferViews[acc.bufferView];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(m.buffers.size()))
        fail(path, "index bufferView points to a missing buffer");
    const auto& buf = m.buffers[bv.buffer].data;
    int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType));
    if (csize != 1 && csize != 2 && csize != 4) fail(path, "indices have an invalid component type");
    std::size_t stride = bv.byteStride ? bv.byteStride : std::size_t(csize);
    std::size_t start = bv.byteOffset + acc.byteOffset;
    if (acc.count > 0 && start + stride * (acc.count - 1) + csize > buf.size())
        fail(path, "index accessor reads past the end of its buffer");
    std::vector<uint32_t> out(acc.count);
    for (std::size_t i = 0; i < acc.count; ++i) {
        const unsigned char* q = buf.data() + start + stride * i;
        if (csize == 1) out[i] = *q;
        if (csize == 2) {
            uint16_t s;
            std::memcpy(&s, q, 2);
            out[i] = s;
        }
        if (csize == 4) std::memcpy(&out[i], q, 4);
    }
    return out;
}

glm::mat4 nodeMatrix(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) {
        glm::mat4 m;
        for (int i = 0; i < 16; ++i) glm::value_ptr(m)[i] = static_cast<float>(n.matrix[i]);
        return m;
    }
    glm::mat4 m(1.0f);
    if (n.translation.size() == 3)
        m = glm::translate(m, glm::vec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4)
        m *= glm::mat4_cast(glm::quat(static_cast<float>(n.rotation[3]), static_cast<float>(n.rotation[0]),
                                      static_cast<float>(n.rotation[1]), static_cast<float>(n.rotation[2])));
    if (n.scale.size() == 3) m = glm::scale(m, glm::vec3(n.scale[0], n.scale[1], n.scale[2]));
    return m;
}

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

int textureImage(const tinygltf::Model& m, int texture, const std::string& path) {
    if (texture < 0) return -1;
    if (texture >= static_cast<int>(m.textures.size())) fail(path, "material names a missing texture");
    int src = m.textures[texture].source;
    if (src < 0 || src >= static_cast<int>(m.images.size())) fail(path, "texture names a missing image");
    return src;
}

}  // namespace

Scene loadGltf(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail(path, "no such file");
    Sandbox sandbox{fs::weakly_canonical(fs::absolute(path)).parent_path(), {}};
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({sandboxExists, sandboxExpand, sandboxRead, sandboxWrite, &sandbox});
    tinygltf::Model model;
    std::string err, warn;
    bool binary = fs::path(path).extension() == ".glb";
    bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                     : loader.LoadASCIIFromFile(&model, &err, &warn, path);
    if (!ok && !sandbox.refused.empty())
        fail(path, "refused to read '" + sandbox.refused + "': outside the scene folder");
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        fail(path, "not a loadable glTF 2.0 file: " + (err.empty() ? warn : err));
    }
    for (const auto& e : model.extensionsRequired)
        if (e == "KHR_draco_mesh_compression" || e == "EXT_meshopt_compression" ||
            e == "KHR_mesh_quantization")
            fail(path, "uses " + e + ", which Bodhi does not decode; re-export without compression");

    Scene scene;
    scene.sourcePath = path;
    scene.name = fs::path(path).stem().string();

    for (const auto& img : model.images) {
        Image out;
        if (img.width <= 0 || img.height <= 0 || img.image.empty())
            fail(path, "image '" + img.name + img.uri + "' has no pixel data");
        out.width = img.width;
        out.height = img.height;
        int comp = img.component;
        if (img.bits != 8) fail(path, "image '" + img.uri + "' is not 8 bits per channel");
        if (img.image.size() != std::size_t(img.width) * img.height * comp)
            fail(path, "image '" + img.uri + "' has the wrong size");
        out.rgba8.resize(std::size_t(img.width) * img.height * 4);
        for (std::size_t i = 0; i < std::size_t(img.width) * img.height; ++i)
            for (int c = 0; c < 4; ++c)
                out.rgba8[i * 4 + c] = c < comp ? img.image[i * comp + c]
                                       : c == 3 ? 255
                                                : img.image[i * comp];
        scene.images.push_back(std::move(out));
    }

    for (const auto& mat : model.materials) {
        Material out;
        out.name = mat.name;
        const auto& pbr = mat.pbrMetallicRoughness;
        if (pbr.baseColorFactor.size() == 4)
            out.baseColor = glm::vec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1],
                                      pbr.baseColorFactor[2], pbr.baseColorFactor[3]);
        out.roughness = static_cast<float>(std::clamp(pbr.roughnessFactor, 0.0, 1.0));
        out.albedoImage = textureImage(model, pbr.baseColorTexture.index, path);
        out.normalImage = textureImage(model, mat.normalTexture.index, path);
        if (out.albedoImage >= 0) scene.images[out.albedoImage].srgb = true;
        if (mat.extras.Has("bodhi_height_texture"))
            out.heightImage =
                textureImage(model, mat.extras.Get("bodhi_height_texture").GetNumberAsInt(), path);
        if (mat.extras.Has("bodhi_uv_scale"))
            out.uvScale = static_cast<float>(mat.extras.Get("bodhi_uv_scale").GetNumberAsDouble());
        if (mat.extras.Has("bodhi_height_to_roughness"))
            out.heightToRoughness = static_cast<float>(
                mat.extras.Get("bodhi_height_to_roughness").GetNumberAsDouble());
        if (!std::isfinite(out.uvScale) || out.uvScale <= 0) out.uvScale = 1.0f;
        scene.materials.push_back(out);
    }
    if (scene.materials.empty()) scene.materials.push_back(Material{});
    const int defaultMaterial = static_cast<int>(scene.materials.size());
    scene.materials.push_back(Material{});  // for primitives without a material

    std::function<void(int, const glm::mat4&, int)> visit = [&](int nodeIndex, const glm::mat4& parent,
                                                                 int depth) {
        if (nodeIndex < 0 || nodeIndex >= static_cast<int>(model.nodes.size()))
            fail(path, "scene names a missing node");
        if (depth > 64) fail(path, "node hierarchy deeper than 64 (a cycle?)");
        const auto& node = model.nodes[nodeIndex];
        glm::mat4 world = parent * nodeMatrix(node);
        glm::mat3 normalMat = glm::transpose(glm::inverse(glm::mat3(world)));
        if (node.mesh >= static_cast<int>(model.meshes.size())) fail(path, "node names a missing mesh");
        if (node.mesh >= 0) {
            for (const auto& prim : model.meshes[node.mesh].primitives) {
                if (prim.extensions.count("KHR_draco_mesh_compression"))
                    fail(path, "uses KHR_draco_mesh_compression, which Bodhi does not decode");
                if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) continue;
                auto pos = prim.attributes.find("POSITION");
                if (pos == prim.attributes.end()) fail(path, "primitive without POSITION");
                auto P = readFloats(model, pos->second, 3, path, "POSITION");
                std::size_t n = P.size() / 3;
                std::vector<float> N, T, UV;
                if (auto a = prim.attributes.find("NORMAL"); a != prim.attributes.end())
                    N = readFloats(model, a->second, 3, path, "NORMAL");
                if (auto a = prim.attributes.find("TANGENT"); a != prim.attributes.end())
                    T = readFloats(model, a->second, 4, path, "TANGENT");
                if (auto a = prim.attributes.find("TEXCOORD_0"); a != prim.attributes.end())
                    UV = readFloats(model, a->second, 2, path, "TEXCOORD_0");
                if ((!N.empty() && N.size() != n * 3) || (!T.empty() && T.size() != n * 4) ||
                    (!UV.empty() && UV.size() != n * 2))
                    fail(path, "vertex attributes of one primitive differ in count");
                std::vector<uint32_t> idx;
                if (prim.indices >= 0) {
                    idx = readIndices(model, prim.indices, path);
                } else {
                    idx.resize(n);
                    for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<uint32_t>(i);
                }
                if (idx.size() % 3) fail(path, "triangle index count is not a multiple of 3");
                for (uint32_t i : idx)
                    if (i >= n)
                        fail(path, "index " + std::to_string(i) + " out of range (the primitive has " +
                                       std::to_string(n) + " vertices)");
                std::vector<Vertex> verts(n);
                bool needNormals = N.empty(), needTangents = T.empty();
                for (std::size_t i = 0; i < n; ++i) {
                    glm::vec3 p(P[i * 3], P[i * 3 + 1], P[i * 3 + 2]);
                    if (!finite(p))
                        fail(path, "vertex " + std::to_string(i) + " has a non-finite position");
                    verts[i].position = glm::vec3(world * glm::vec4(p, 1.0f));
                    if (!finite(verts[i].position)) fail(path, "node transform makes positions non-finite");
                    if (!N.empty()) {
                        glm::vec3 nn = normalMat * glm::vec3(N[i * 3], N[i * 3 + 1], N[i * 3 + 2]);
                        float len = glm::length(nn);
                        if (!std::isfinite(len) || len < 1e-8f) needNormals = true;  // repaired below
                        verts[i].normal = len > 1e-8f && std::isfinite(len) ? nn / len : glm::vec3(0);
                    }
                    if (!UV.empty()) {
                        verts[i].uv = glm::vec2(UV[i * 2], UV[i * 2 + 1]);
                        if (!std::isfinite(verts[i].uv.x) || !std::isfinite(verts[i].uv.y))
                            verts[i].uv = glm::vec2(0);
                    }
                    if (!T.empty()) {
                        glm::vec3 t = glm::mat3(world) * glm::vec3(T[i * 4], T[i * 4 + 1], T[i * 4 + 2]);
                        float len = glm::length(t);
                        if (!std::isfinite(len) || len < 1e-8f) needTangents = true;
                        verts[i].tangent = glm::vec4(len > 1e-8f ? t / len : glm::vec3(1, 0, 0),
                                                     T[i * 4 + 3] < 0 ? -1.0f : 1.0f);
                    }
                }
                if (needNormals) generateNormals(verts, idx);
                if (needTangents) generateTangents(verts, idx);
                Mesh mesh;
                mesh.firstIndex = static_cast<uint32_t>(scene.indices.size());
                mesh.indexCount = static_cast<uint32_t>(idx.size());
                mesh.material = prim.material >= 0 && prim.material < defaultMaterial ? prim.material
                                                                                       : defaultMaterial;
                uint32_t base = static_cast<uint32_t>(scene.vertices.size());
                for (auto& v : verts) scene.bounds.add(v.position);
                scene.vertices.insert(scene.vertices.end(), verts.begin(), verts.end());
                for (uint32_t i : idx) scene.indices.push_back(base + i);
                scene.meshes.push_back(mesh);
            }
        }
        for (int c : node.children) visit(c, world, depth + 1);
    };

    int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (!model.scenes.empty()) {
        if (sceneIndex >= static_cast<int>(model.scenes.size())) fail(path, "defaultScene out of range");
        for (int n : model.scenes[sceneIndex].nodes) visit(n, glm::mat4(1.0f), 0);
    } else {
        for (int i = 0; i < static_cast<int>(model.nodes.size()); ++i) visit(i, glm::mat4(1.0f), 0);
    }
    if (scene.indices.empty()) fail(path, "contains no triangles");
    return scene;
}

void generateNormals(std::vector<Vertex>& v, const std::vector<uint32_t>& idx) {
    std::vector<glm::vec3> acc(v.size(), glm::vec3(0));
    for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
        glm::vec3 a = v[idx[i]].position, b = v[idx[i + 1]].position, c = v[idx[i + 2]].position;
        glm::vec3 n = glm::cross(b - a, c - a);  // length = 2 * area: area weighting for free
        for (int k = 0; k < 3; ++k) acc[idx[i + k]] += n;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
        float len = glm::length(acc[i]);
        v[i].normal = len > 1e-20f && std::isfinite(len) ? acc[i] / len : glm::vec3(0, 1, 0);
    }
}

void generateTangents(std::vector<Vertex>& v, const std::vector<uint32_t>& idx) {
    std::vector<glm::vec3> tan(v.size(), glm::vec3(0)), bit(v.size(), glm::vec3(0));
    for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
        const Vertex &a = v[idx[i]], &b = v[idx[i + 1]], &c = v[idx[i + 2]];
        glm::vec3 e1 = b.position - a.position, e2 = c.position - a.position;
        glm::vec2 d1 = b.uv - a.uv, d2 = c.uv - a.uv;
        float det = d1.x * d2.y - d2.x * d1.y;
        if (std::abs(det) < 1e-12f) continue;
        float r = 1.0f / det;
        glm::vec3 t = (e1 * d2.y - e2 * d1.y) * r, bt = (e2 * d1.x - e1 * d2.x) * r;
        for (int k = 0; k < 3; ++k) {
            tan[idx[i + k]] += t;
            bit[idx[i + k]] += bt;
        }
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
        glm::vec3 n = v[i].normal;
        glm::vec3 t = tan[i] - n * glm::dot(n, tan[i]);  // Gram-Schmidt
        float len = glm::length(t);
        if (!(len > 1e-12f) || !std::isfinite(len)) {
            // No usable UVs: any unit vector orthogonal to n keeps the TBN valid.
            glm::vec3 ref = std::abs(n.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
            t = glm::normalize(glm::cross(ref, n));
            v[i].tangent = glm::vec4(t, 1.0f);
            continue;
        }
        t /= len;
        float w = glm::dot(glm::cross(n, t), bit[i]) < 0.0f ? -1.0f : 1.0f;
        v[i].tangent = glm::vec4(t, w);
    }
}

}  // namespace bodhi::scene
