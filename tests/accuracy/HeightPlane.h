#pragma once
// The square y = 0 over x, z in [-half, half], facing +y, uv 0..1 across it (u along +x, v along
// +z), with the tangent frame that matches (the bitangent, cross(n, t) x -1, is +z): the plane
// the relief tests put their generated height maps on.
#include "renderer/scene/Scene.h"

namespace bodhi::accuracy::test {

inline scene::Scene uvPlane(float half) {
    scene::Scene s;
    for (glm::vec2 c : {glm::vec2(-1, -1), {-1, 1}, {1, 1}, {1, -1}}) {
        scene::Vertex v{};
        v.position = {c.x * half, 0.0f, c.y * half};
        v.normal = {0, 1, 0};
        v.uv = (c + 1.0f) * 0.5f;
        v.tangent = {1, 0, 0, -1};
        s.vertices.push_back(v);
        s.bounds.add(v.position);
    }
    s.indices = {0, 1, 2, 0, 2, 3};
    return s;
}

}  // namespace bodhi::accuracy::test
