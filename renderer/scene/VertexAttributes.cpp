// Generated vertex attributes: area-weighted smooth normals and UV-derived tangents (Scene.h).
#include <cmath>

#include "renderer/scene/Scene.h"

namespace bodhi::scene {

void generateNormals(std::vector<Vertex>& v, const std::vector<uint32_t>& idx) {
    std::vector<glm::vec3> acc(v.size(), glm::vec3(0));
    for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
        glm::vec3 a = v[idx[i]].position, b = v[idx[i + 1]].position, c = v[idx[i + 2]].position;
        glm::vec3 n = glm::cross(b - a, c - a);  // length = 2 * area: area weighting for free
        for (int k = 0; k < 3; ++k) acc[idx[i + k]] += n;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
        float len = glm::length(acc[i]);
        v[i].normal = len > 1e-30f && std::isfinite(len) ? acc[i] / len : glm::vec3(0, 1, 0);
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
