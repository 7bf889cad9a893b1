// Decoded meshes placed at their instances (Placement.h).
#include "renderer/scene/gltf/Placement.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {
namespace {

// A primitive at one instance, before it joins the scene.
struct Placed {
    std::vector<Vertex> verts;
    std::vector<std::uint32_t> idx;
    std::vector<glm::vec4> col;
    bool needNormals = false, needTangents = false;
};

// The primitive's vertices in scene space; normals by the inverse transpose, tangents by the
// linear part, each renormalised (an unusable one is flagged for repair).
Placed transform(const Decoded& d, const glm::dmat4& world, const glm::dvec3& origin) {
    const glm::dmat3 linear(world);
    const glm::dmat3 normalMat = glm::transpose(glm::inverse(linear));
    const std::size_t n = d.pos.size();
    Placed out;
    out.verts.resize(n);
    out.needNormals = d.nrm.empty();
    out.needTangents = d.tan.empty();
    for (std::size_t i = 0; i < n; ++i) {
        Vertex& v = out.verts[i];
        glm::dvec3 p = glm::dvec3(world * glm::dvec4(glm::dvec3(d.pos[i]), 1.0)) - origin;
        v.position = glm::vec3(p);  // finite: the bounds were checked in pass 1
        if (!d.nrm.empty()) {
            glm::dvec3 nn = normalMat * glm::dvec3(d.nrm[i]);
            double len = glm::length(nn);
            if (!std::isfinite(len) || len < 1e-12) out.needNormals = true;  // repaired later
            v.normal = std::isfinite(len) && len >= 1e-12 ? glm::vec3(nn / len) : glm::vec3(0);
        }
        if (!d.uv.empty()) v.uv = d.uv[i];
        if (!d.tan.empty()) {
            glm::dvec3 t = linear * glm::dvec3(glm::vec3(d.tan[i]));
            double len = glm::length(t);
            if (!std::isfinite(len) || len < 1e-12) out.needTangents = true;
            v.tangent = glm::vec4(
                std::isfinite(len) && len >= 1e-12 ? glm::vec3(t / len) : glm::vec3(1, 0, 0),
                d.tan[i].w < 0 ? -1.0f : 1.0f);
        }
    }
    out.idx = d.idx;
    // A mirroring transform flips the winding (glTF §3.7.4).
    if (glm::determinant(linear) < 0)
        for (std::size_t i = 0; i + 2 < out.idx.size(); i += 3)
            std::swap(out.idx[i + 1], out.idx[i + 2]);
    out.col = d.col;
    return out;
}

// glTF 2.0 §3.7.2.1: without NORMAL a client must use flat normals. Each triangle gets its own
// three vertices (at most 3 per counted triangle).
void flatten(Placed& p) {
    std::vector<Vertex> flat;
    std::vector<glm::vec4> flatCol;
    flat.reserve(p.idx.size());
    for (std::size_t i = 0; i + 2 < p.idx.size(); i += 3) {
        const glm::vec3 a = p.verts[p.idx[i]].position, b = p.verts[p.idx[i + 1]].position,
                        c = p.verts[p.idx[i + 2]].position;
        const glm::vec3 fn = glm::cross(b - a, c - a);
        const float len = glm::length(fn);
        const glm::vec3 nrm = len > 1e-30f && std::isfinite(len) ? fn / len : glm::vec3(0, 1, 0);
        for (int k = 0; k < 3; ++k) {
            flat.push_back(p.verts[p.idx[i + k]]);
            flat.back().normal = nrm;
            if (!p.col.empty()) flatCol.push_back(p.col[p.idx[i + k]]);
        }
    }
    p.verts = std::move(flat);
    p.col = std::move(flatCol);
    p.idx.resize(p.verts.size());
    for (std::size_t i = 0; i < p.idx.size(); ++i) p.idx[i] = static_cast<std::uint32_t>(i);
}

// Appends a placed primitive to the scene; colours start (white for what came before) with the
// first primitive that has them.
void append(const Placed& p, int material, bool& anyColor, Scene& scene) {
    if (!p.col.empty() && !anyColor) {
        anyColor = true;
        scene.colors.assign(scene.vertices.size(), glm::vec4(1.0f));
    }
    Mesh mesh;
    mesh.firstIndex = static_cast<std::uint32_t>(scene.indices.size());
    mesh.indexCount = static_cast<std::uint32_t>(p.idx.size());
    mesh.material = material;
    const auto base = static_cast<std::uint32_t>(scene.vertices.size());
    for (const auto& v : p.verts) scene.bounds.add(v.position);
    scene.vertices.insert(scene.vertices.end(), p.verts.begin(), p.verts.end());
    if (anyColor) {
        if (p.col.empty())
            scene.colors.resize(scene.vertices.size(), glm::vec4(1.0f));
        else
            scene.colors.insert(scene.colors.end(), p.col.begin(), p.col.end());
    }
    for (std::uint32_t i : p.idx) scene.indices.push_back(base + i);
    if (mesh.indexCount) scene.meshes.push_back(mesh);
}

}  // namespace

glm::dvec3 drawnOrigin(const std::string& path, const tinygltf::Model& model,
                       const std::vector<Instance>& instances, DecodedMeshes& meshes) {
    glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
    for (const auto& inst : instances) {
        const auto& node = model.nodes[inst.node];
        if (node.mesh < 0) continue;
        for (const auto& d : meshes(node.mesh))
            for (std::size_t i = 0; i < d.pos.size(); ++i) {
                glm::dvec3 p = glm::dvec3(inst.world * glm::dvec4(glm::dvec3(d.pos[i]), 1.0));
                if (!finite(p))
                    fail(path, "nodes[" + std::to_string(inst.node) +
                                   "]: its transform puts vertex " + std::to_string(i) +
                                   " at a non-finite position");
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
            }
    }
    if (lo.x > hi.x) {
        bool anyMesh = false;
        for (const auto& inst : instances) anyMesh |= model.nodes[inst.node].mesh >= 0;
        fail(path, anyMesh
                       ? "contains no triangles (only points or lines, which Bodhi does not draw)"
                       : "contains no triangles (no node of its scene has a mesh)");
    }
    const glm::dvec3 ext = hi - lo;
    const double size = std::max({ext.x, ext.y, ext.z});
    const double far = std::max({std::abs(lo.x), std::abs(lo.y), std::abs(lo.z), std::abs(hi.x),
                                 std::abs(hi.y), std::abs(hi.z)});
    if (!(size > 0.0))
        fail(path, "every drawn vertex is at one point (a zero scale?): nothing would be visible");
    if (size < kMinSceneSize || size > kMaxSceneSize)
        fail(path, "the drawn scene is " + std::to_string(size) +
                       " units across; Bodhi renders scenes " + std::to_string(kMinSceneSize) +
                       " to " + std::to_string(kMaxSceneSize) + " units across");
    return far / size > kRecentreRatio ? (lo + hi) * 0.5 : glm::dvec3(0.0);
}

void placeInstances(const tinygltf::Model& model, const std::vector<Instance>& instances,
                    DecodedMeshes& meshes, Scene& scene) {
    bool anyColor = false;
    for (const auto& inst : instances) {
        const auto& node = model.nodes[inst.node];
        if (node.mesh < 0) continue;
        for (const auto& d : meshes(node.mesh)) {
            Placed p = transform(d, inst.world, scene.origin);
            if (d.nrm.empty())
                flatten(p);
            else if (p.needNormals)
                generateNormals(p.verts, p.idx);  // repairs the unusable ones
            if (p.needTangents) generateTangents(p.verts, p.idx);
            append(p, d.material, anyColor, scene);
        }
    }
}

}  // namespace bodhi::scene::gltf
