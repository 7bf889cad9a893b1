#include "accuracy/StressScenes.h"

#include <tiny_gltf.h>

#include <stdexcept>

#include <glm/glm.hpp>

namespace bodhi::accuracy {
namespace {

struct MeshData {
    std::vector<float> positions, normals, uvs;
    std::vector<std::uint32_t> indices;
    glm::vec3 lo{1e30f}, hi{-1e30f};

    void quad(glm::vec3 o, glm::vec3 du, glm::vec3 dv) {
        glm::vec3 n = glm::normalize(glm::cross(du, dv));
        auto base = std::uint32_t(positions.size() / 3);
        const glm::vec3 corners[4] = {o, o + du, o + du + dv, o + dv};
        const float uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
        for (int i = 0; i < 4; ++i) {
            positions.insert(positions.end(), {corners[i].x, corners[i].y, corners[i].z});
            normals.insert(normals.end(), {n.x, n.y, n.z});
            uvs.insert(uvs.end(), {uv[2 * i], uv[2 * i + 1]});
            lo = glm::min(lo, corners[i]);
            hi = glm::max(hi, corners[i]);
        }
        indices.insert(indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
    // Axis-aligned box, outward faces wound counter-clockwise.
    void box(glm::vec3 mn, glm::vec3 mx) {
        glm::vec3 s = mx - mn;
        glm::vec3 x(s.x, 0, 0), y(0, s.y, 0), z(0, 0, s.z);
        quad(mn, z, y);      // -X
        quad(mn + x, y, z);  // +X
        quad(mn, x, z);      // -Y
        quad(mn + y, z, x);  // +Y
        quad(mn, y, x);      // -Z
        quad(mn + z, x, y);  // +Z
    }
};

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

int addAccessor(tinygltf::Model& m, int view, int compType, int type, std::size_t count,
                std::vector<double> mn = {}, std::vector<double> mx = {}) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = compType;
    a.type = type;
    a.count = count;
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    m.accessors.push_back(a);
    return int(m.accessors.size() - 1);
}

void addMesh(tinygltf::Model& m, const MeshData& d, int material, const std::string& name) {
    tinygltf::Primitive p;
    p.mode = TINYGLTF_MODE_TRIANGLES;
    p.material = material;
    std::size_t n = d.positions.size() / 3;
    p.attributes["POSITION"] = addAccessor(
        m, addView(m, d.positions.data(), d.positions.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
        TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n, {d.lo.x, d.lo.y, d.lo.z},
        {d.hi.x, d.hi.y, d.hi.z});
    p.attributes["NORMAL"] = addAccessor(
        m, addView(m, d.normals.data(), d.normals.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
        TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
    p.attributes["TEXCOORD_0"] =
        addAccessor(m, addView(m, d.uvs.data(), d.uvs.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                    TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
    p.indices = addAccessor(
        m, addView(m, d.indices.data(), d.indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
        TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, d.indices.size());
    tinygltf::Mesh mesh;
    mesh.name = name;
    mesh.primitives.push_back(p);
    m.meshes.push_back(mesh);
    tinygltf::Node node;
    node.name = name;
    node.mesh = int(m.meshes.size() - 1);
    m.nodes.push_back(node);
    m.scenes[0].nodes.push_back(int(m.nodes.size() - 1));
}

int addMaterial(tinygltf::Model& m, const std::string& name, glm::vec3 color, double roughness) {
    tinygltf::Material mat;
    mat.name = name;
    mat.pbrMetallicRoughness.baseColorFactor = {color.r, color.g, color.b, 1.0};
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = roughness;
    m.materials.push_back(mat);
    return int(m.materials.size() - 1);
}

}  // namespace

const std::vector<std::string>& stressSceneNames() {
    static const std::vector<std::string> names = {"stacked", "thin", "grazing"};
    return names;
}

void writeStressScene(const std::string& name, const std::string& path) {
    tinygltf::Model m;
    m.asset.version = "2.0";
    m.asset.generator = "bodhi accuracy stress scenes";
    m.buffers.resize(1);
    m.scenes.resize(1);
    m.defaultScene = 0;
    int grey = addMaterial(m, "ground", {0.6f, 0.6f, 0.58f}, 0.7);
    int clay = addMaterial(m, "occluders", {0.7f, 0.45f, 0.3f}, 0.4);
    MeshData ground, props;
    ground.quad({-2, 0, -2}, {0, 0, 4}, {4, 0, 0});  // +Y facing, 4 x 4 at y = 0
    if (name == "stacked") {
        // Two overlapping slabs: the receiver under both sees a large depth gap to the lower
        // slab in the filtered moments, the classic VSM bleeding configuration.
        props.box({-0.6f, 0.9f, -0.6f}, {0.6f, 0.95f, 0.6f});
        props.box({-0.3f, 0.35f, -0.9f}, {0.9f, 0.4f, 0.3f});
        props.box({-0.15f, 0.0f, -0.15f}, {0.15f, 0.3f, 0.15f});
    } else if (name == "thin") {
        // Poles 1 cm across (about a texel of a 512 map over this scene) and a thin railing.
        for (int i = 0; i < 9; ++i) {
            float x = -0.8f + 0.2f * i;
            props.box({x - 0.005f, 0.0f, -0.005f}, {x + 0.005f, 0.8f, 0.005f});
        }
        props.box({-0.85f, 0.8f, -0.01f}, {0.85f, 0.82f, 0.01f});
        props.box({-0.5f, 0.0f, 0.4f}, {0.5f, 0.02f, 0.42f});   // a thin plank on the ground
        props.box({-0.02f, 0.0f, -0.6f}, {0.02f, 0.5f, 0.6f});  // a thin wall: AO halo test
    } else if (name == "grazing") {
        props.box({-0.7f, 0.0f, -0.3f}, {-0.3f, 0.4f, 0.1f});
        props.box({0.1f, 0.0f, -0.5f}, {0.4f, 0.25f, 0.5f});
        props.box({-0.2f, 0.0f, 0.4f}, {0.6f, 0.1f, 0.6f});
        // A gently sloped ramp (5 degrees): almost parallel to the grazing sun.
        props.quad({-1.2f, 0.001f, -1.0f}, {0.0f, 0.0f, 0.6f}, {2.0f, 0.17f, 0.0f});
    } else {
        throw std::invalid_argument("unknown stress scene '" + name + "'");
    }
    addMesh(m, ground, grey, "ground");
    addMesh(m, props, clay, name);  // more triangles than the ground: the camera frames it
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToFile(&m, path, false, false, false, true))
        throw std::runtime_error("cannot write " + path);
}

SceneCase stressSceneCase(const std::string& name, const std::string& path,
                          const protocol::FrameDesc& base) {
    SceneCase c;
    c.name = name;
    c.scenePath = path;
    c.desc = base;
    if (name == "grazing") c.desc.light.direction = {-0.98f, -0.14f, -0.12f};
    return c;
}

}  // namespace bodhi::accuracy
