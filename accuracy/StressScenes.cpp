#include "accuracy/StressScenes.h"

#include "renderer/scene/GltfWriter.h"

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

// Appends a mesh to the scene with its own material (scene::saveGltf writes it).
void append(scene::Scene& sc, const MeshData& d, const std::string& name, glm::vec3 color,
            float roughness) {
    scene::Mesh mesh;
    mesh.firstIndex = std::uint32_t(sc.indices.size());
    mesh.indexCount = std::uint32_t(d.indices.size());
    mesh.material = int(sc.materials.size());
    scene::Material mat;
    mat.name = name;
    mat.baseColor = glm::vec4(color, 1.0f);
    mat.roughness = roughness;
    sc.materials.push_back(mat);
    auto base = std::uint32_t(sc.vertices.size());
    for (std::size_t i = 0; i < d.positions.size() / 3; ++i) {
        scene::Vertex v{};
        v.position = {d.positions[3 * i], d.positions[3 * i + 1], d.positions[3 * i + 2]};
        v.normal = {d.normals[3 * i], d.normals[3 * i + 1], d.normals[3 * i + 2]};
        v.uv = {d.uvs[2 * i], d.uvs[2 * i + 1]};
        sc.vertices.push_back(v);
    }
    for (auto i : d.indices) sc.indices.push_back(base + i);
    sc.meshes.push_back(mesh);
}

}  // namespace

const std::vector<std::string>& stressSceneNames() {
    static const std::vector<std::string> names = {"stacked", "thin", "grazing"};
    return names;
}

void writeStressScene(const std::string& name, const std::string& path) {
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
    scene::Scene sc;
    append(sc, ground, "ground", {0.6f, 0.6f, 0.58f}, 0.7f);
    append(sc, props, "occluders", {0.7f, 0.45f, 0.3f}, 0.4f);  // more triangles: the camera frames it
    scene::saveGltf(sc, path);
}

SceneCase stressSceneCase(const std::string& name, const std::string& path,
                          const core::FrameDesc& base) {
    SceneCase c;
    c.name = name;
    c.scenePath = path;
    c.desc = base;
    if (name == "grazing") c.desc.light.direction = {-0.98f, -0.14f, -0.12f};
    return c;
}

}  // namespace bodhi::accuracy
