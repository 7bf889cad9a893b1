// The node tree expanded with an instance and triangle budget (NodeTree.h).
#include "renderer/scene/gltf/NodeTree.h"

#include <optional>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/scene/gltf/Accessors.h"
#include "renderer/scene/gltf/Primitives.h"
#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {
namespace {

struct Cost {
    std::uint64_t triangles = 0, vertices = 0;
};

// One expansion of the tree: the instances so far, their cost, and the nodes on the current path
// (a node met again on its own path is a cycle).
class Expansion {
public:
    Expansion(const tinygltf::Model& model, const std::string& path,
              const core::SceneLimits& limits)
        : mModel(model),
          mPath(path),
          mLimits(limits),
          mMeshCost(model.meshes.size()),
          mOnPath(model.nodes.size(), 0) {}

    void visit(int nodeIndex, const glm::dmat4& parent, int depth, const std::string& from);
    std::vector<Instance> take() { return std::move(mInstances); }

private:
    Cost costOfMesh(int meshIndex);
    void count(const std::string& el, int mesh);

    const tinygltf::Model& mModel;
    const std::string& mPath;
    const core::SceneLimits& mLimits;
    std::vector<std::optional<Cost>> mMeshCost;
    std::vector<char> mOnPath;
    std::vector<Instance> mInstances;
    std::uint64_t mTriangles = 0, mVertices = 0;
};

// Triangles and vertices of a mesh from its accessors' counts (each count checked against its
// bufferView first), cached per mesh.
Cost Expansion::costOfMesh(int meshIndex) {
    auto& cached = mMeshCost[meshIndex];
    if (cached) return *cached;
    Cost t;
    const auto& prims = mModel.meshes[meshIndex].primitives;
    for (std::size_t p = 0; p < prims.size(); ++p) {
        const auto& prim = prims[p];
        if (!isTriangles(prim.mode)) continue;
        const std::string el =
            "meshes[" + std::to_string(meshIndex) + "].primitives[" + std::to_string(p) + "]";
        auto pos = prim.attributes.find("POSITION");
        if (pos == prim.attributes.end()) fail(mPath, el + " has no POSITION attribute");
        for (int a : {pos->second, prim.indices})
            if (a != -1 && (a < 0 || a >= int(mModel.accessors.size())))
                fail(mPath, el + ": accessor " + std::to_string(a) + " does not exist");
        for (int a : {pos->second, prim.indices})
            if (a >= 0) checkCountFits(mModel, a, mPath);
        const std::uint64_t vertices = mModel.accessors[pos->second].count;
        const std::uint64_t counted =
            prim.indices >= 0 ? mModel.accessors[prim.indices].count : vertices;
        t.triangles =
            saturatingAdd(t.triangles, trianglesOf(prim.mode == -1 ? 4 : prim.mode, counted));
        t.vertices = saturatingAdd(t.vertices, vertices);
    }
    return *(cached = t);
}

// Adds an instance of mesh `mesh` (at node `el`) to the totals, refused past the limits.
void Expansion::count(const std::string& el, int mesh) {
    const Cost c = costOfMesh(mesh);
    mTriangles = saturatingAdd(mTriangles, c.triangles);
    mVertices = saturatingAdd(mVertices, c.vertices);
    if (mTriangles > mLimits.triangles)
        overLimit(mPath, "instancing " + el + " brings the triangles to", mTriangles,
                  mLimits.triangles, &core::SceneLimits::triangles);
    // Vertices are instanced too; more than three per allowed triangle is no real model.
    if (mVertices > 3 * mLimits.triangles)
        overLimit(mPath, "instancing " + el + " brings the vertices to", mVertices,
                  3 * mLimits.triangles, &core::SceneLimits::triangles);
}

void Expansion::visit(int nodeIndex, const glm::dmat4& parent, int depth, const std::string& from) {
    if (nodeIndex < 0 || nodeIndex >= int(mModel.nodes.size()))
        fail(mPath, from + ": node " + std::to_string(nodeIndex) + " does not exist");
    const std::string el = "nodes[" + std::to_string(nodeIndex) + "]";
    if (mOnPath[nodeIndex]) fail(mPath, el + " is its own ancestor (the node graph has a cycle)");
    if (depth > kMaxDepth) fail(mPath, el + " is nested deeper than " + std::to_string(kMaxDepth));
    if (mInstances.size() + 1 > mLimits.nodeInstances)
        overLimit(mPath, "expanding the node tree reaches " + el + " as instance",
                  mInstances.size() + 1, mLimits.nodeInstances,
                  &core::SceneLimits::nodeInstances);
    const auto& node = mModel.nodes[nodeIndex];
    glm::dmat4 world = parent * nodeMatrix(node);
    mInstances.push_back({nodeIndex, world});
    if (node.mesh >= int(mModel.meshes.size()))
        fail(mPath, el + ": mesh " + std::to_string(node.mesh) + " does not exist");
    if (node.mesh >= 0) count(el, node.mesh);
    mOnPath[nodeIndex] = 1;
    for (int c : node.children) visit(c, world, depth + 1, el + ".children");
    mOnPath[nodeIndex] = 0;
}

}  // namespace

glm::dmat4 nodeMatrix(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) {
        glm::dmat4 m;
        for (int i = 0; i < 16; ++i) glm::value_ptr(m)[i] = n.matrix[i];
        return m;
    }
    glm::dmat4 m(1.0);
    if (n.translation.size() == 3)
        m = glm::translate(m, glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4)
        m *= glm::mat4_cast(
            glm::normalize(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2])));
    if (n.scale.size() == 3) m = glm::scale(m, glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
    return m;
}

std::vector<Instance> expandNodes(const tinygltf::Model& model, const std::string& path,
                                  const core::SceneLimits& limits) {
    Expansion tree(model, path, limits);
    int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (!model.scenes.empty()) {
        if (sceneIndex >= int(model.scenes.size()))
            fail(path, "scene " + std::to_string(sceneIndex) + " does not exist");
        for (int n : model.scenes[sceneIndex].nodes)
            tree.visit(n, glm::dmat4(1.0), 0, "scenes[" + std::to_string(sceneIndex) + "].nodes");
    } else {
        // No scene: glTF leaves it to the application; the roots (nodes nobody parents) are drawn.
        std::vector<char> child(model.nodes.size(), 0);
        for (const auto& n : model.nodes)
            for (int c : n.children)
                if (c >= 0 && c < int(child.size())) child[c] = 1;
        for (int i = 0; i < int(model.nodes.size()); ++i)
            if (!child[i]) tree.visit(i, glm::dmat4(1.0), 0, "nodes");
    }
    return tree.take();
}

}  // namespace bodhi::scene::gltf
