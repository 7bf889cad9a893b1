#include "accuracy/Relief.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "accuracy/MaterialTexture.h"

namespace bodhi::accuracy {
namespace {

const scene::Material* heightMaterial(const scene::Scene& s, const scene::Mesh& mesh) {
    if (mesh.material < 0 || std::size_t(mesh.material) >= s.materials.size()) return nullptr;
    const scene::Material& m = s.materials[std::size_t(mesh.material)];
    const bool has = m.heightImage >= 0 && std::size_t(m.heightImage) < s.images.size() &&
                     s.images[std::size_t(m.heightImage)].width > 0 &&
                     s.images[std::size_t(m.heightImage)].height > 0;
    return has ? &m : nullptr;
}

float cross2(glm::vec2 a, glm::vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// How one height-mapped mesh is displaced.
struct MeshPlan {
    const scene::Mesh* mesh = nullptr;
    const MaterialTexture* height = nullptr;
    float uvScale = 1.0f;
    float depth = 0.0f;   // world units at h = 0
    double needed = 0.0;  // segments a triangle edge needs for kReliefSegmentsPerTexel
    int segments = 0;     // chosen; 0 = not displaced (no uv area)
    std::size_t triangles = 0;
};

// The interpolation of one attribute at integer weights (ka, kb, kc) / n: every triangle that
// shares an edge computes its points there from the same two products, so they coincide.
template <class T>
T blend(const T& a, const T& b, const T& c, float wa, float wb, float wc) {
    return (a * wa + b * wb) + c * wc;
}

// How each height-mapped mesh of `s` is displaced, within `maxTriangles` in all; `heights` holds
// the decoded height maps the plans point to.
std::vector<MeshPlan> planMeshes(const scene::Scene& s, float depthUv, std::size_t maxTriangles,
                                 std::map<int, MaterialTexture>& heights) {
    std::vector<MeshPlan> plans;
    std::size_t total = 0;
    for (const auto& mesh : s.meshes) {
        const scene::Material* m = depthUv > 0.0f ? heightMaterial(s, mesh) : nullptr;
        if (!m) continue;
        MeshPlan p;
        p.mesh = &mesh;
        p.height = &heights.try_emplace(m->heightImage, s.images[std::size_t(m->heightImage)])
                        .first->second;
        p.uvScale = m->uvScale;
        const glm::vec2 texels(p.height->width, p.height->height);
        double worldArea = 0.0, uvArea = 0.0;
        for (std::uint32_t i = mesh.firstIndex; i + 2 < mesh.firstIndex + mesh.indexCount; i += 3) {
            const scene::Vertex &a = s.vertices[s.indices[i]], &b = s.vertices[s.indices[i + 1]],
                                &c = s.vertices[s.indices[i + 2]];
            worldArea +=
                0.5 * glm::length(glm::cross(b.position - a.position, c.position - a.position));
            const glm::vec2 ta = a.uv * p.uvScale * texels, tb = b.uv * p.uvScale * texels,
                            tc = c.uv * p.uvScale * texels;
            const double areaTexels = 0.5 * std::abs(double(cross2(tb - ta, tc - ta)));
            uvArea += areaTexels / (double(texels.x) * texels.y);
            const double longest =
                std::max({glm::length(tb - ta), glm::length(tc - tb), glm::length(ta - tc)});
            // The grid's n from the area, and from the longest edge for slivers.
            p.needed = std::max({p.needed, std::sqrt(2.0 * areaTexels) * kReliefSegmentsPerTexel,
                                 longest / std::sqrt(2.0) * kReliefSegmentsPerTexel});
            ++p.triangles;
        }
        if (!(uvArea > 0.0) || !(worldArea > 0.0) || p.triangles == 0) continue;
        p.depth = depthUv * float(std::sqrt(worldArea / uvArea));
        // (Less a rounding margin: a 64-texel leg needs 64 segments, not 65.)
        p.segments =
            int(std::clamp(std::ceil(p.needed * (1.0 - 1e-6)), 1.0, double(kMaxReliefSegments)));
        total += std::size_t(p.segments) * p.segments * p.triangles;
        plans.push_back(p);
    }
    // Over budget: every mesh coarsened by the same factor, at least one segment an edge.
    if (total > maxTriangles) {
        const double f = std::sqrt(double(maxTriangles) / double(total));
        for (auto& p : plans) p.segments = std::max(1, int(std::floor(p.segments * f)));
    }
    return plans;
}

// Triangle `first` (its first index) of plan p's mesh as an n x n grid of displaced
// micro-triangles, appended to out.
void appendMicroTriangles(const scene::Scene& s, const MeshPlan& p, std::uint32_t first,
                          ReliefScene& out) {
    const int n = p.segments;
    const MaterialTexture& ht = *p.height;
    const glm::vec2 texel(1.0f / float(ht.width), 1.0f / float(ht.height));
    const bool colors = !s.colors.empty();
    const std::uint32_t ia = s.indices[first], ib = s.indices[first + 1], ic = s.indices[first + 2];
    const scene::Vertex &a = s.vertices[ia], &b = s.vertices[ib], &c = s.vertices[ic];
    // dP/du and dP/dv of the triangle (uv after the material's uv scale).
    const glm::vec2 d1 = (b.uv - a.uv) * p.uvScale, d2 = (c.uv - a.uv) * p.uvScale;
    const glm::vec3 e1 = b.position - a.position, e2 = c.position - a.position;
    const float det = cross2(d1, d2);
    const bool mapped = std::abs(det) > 1e-12f;
    const glm::vec3 tu = mapped ? (e1 * d2.y - e2 * d1.y) / det : glm::vec3(0.0f);
    const glm::vec3 tv = mapped ? (e2 * d1.x - e1 * d2.x) / det : glm::vec3(0.0f);
    const auto base = std::uint32_t(out.scene.vertices.size());
    // Vertex (j, k) of the grid: weights ((n - j - k), j, k) / n of a, b, c.
    for (int j = 0; j <= n; ++j)
        for (int k = 0; k + j <= n; ++k) {
            const float wa = float(n - j - k) / float(n), wb = float(j) / float(n),
                        wc = float(k) / float(n);
            scene::Vertex v{};
            v.uv = blend(a.uv, b.uv, c.uv, wa, wb, wc);
            v.tangent = blend(a.tangent, b.tangent, c.tangent, wa, wb, wc);
            glm::vec3 nrm = blend(a.normal, b.normal, c.normal, wa, wb, wc);
            const float len = glm::length(nrm);
            nrm = len > 0.0f ? nrm / len : glm::vec3(0.0f);
            const glm::vec2 uv = v.uv * p.uvScale;
            const float h = ht.sample(uv).r;
            v.position = blend(a.position, b.position, c.position, wa, wb, wc) -
                         nrm * (p.depth * (1.0f - h));
            // The displaced surface S = P - N depth (1 - h): dS/du = dP/du + N depth dh/du
            // (the height's gradient by central differences a texel apart).
            const float hu = (ht.sample(uv + glm::vec2(texel.x, 0)).r -
                              ht.sample(uv - glm::vec2(texel.x, 0)).r) /
                             (2.0f * texel.x);
            const float hv = (ht.sample(uv + glm::vec2(0, texel.y)).r -
                              ht.sample(uv - glm::vec2(0, texel.y)).r) /
                             (2.0f * texel.y);
            glm::vec3 sn = glm::cross(tu + nrm * (p.depth * hu), tv + nrm * (p.depth * hv));
            if (glm::dot(sn, nrm) < 0.0f) sn = -sn;
            const float snLen = glm::length(sn);
            v.normal = mapped && snLen > 0.0f ? sn / snLen : nrm;
            out.scene.vertices.push_back(v);
            if (colors)
                out.scene.colors.push_back(
                    blend(s.colors[ia], s.colors[ib], s.colors[ic], wa, wb, wc));
        }
    // Row j holds n + 1 - j vertices.
    auto at = [&](int j, int k) { return base + std::uint32_t(j * (n + 1) - j * (j - 1) / 2 + k); };
    for (int j = 0; j < n; ++j)
        for (int k = 0; k + j < n; ++k) {
            out.scene.indices.insert(out.scene.indices.end(),
                                     {at(j, k), at(j + 1, k), at(j, k + 1)});
            if (j + k + 2 <= n)
                out.scene.indices.insert(out.scene.indices.end(),
                                         {at(j + 1, k), at(j + 1, k + 1), at(j, k + 1)});
        }
}

}  // namespace

bool hasHeightFields(const scene::Scene& s) {
    for (const auto& mesh : s.meshes)
        if (heightMaterial(s, mesh)) return true;
    return false;
}

ReliefScene displaceHeightFields(const scene::Scene& s, float depthUv, std::size_t maxTriangles) {
    ReliefScene out;
    out.scene.name = s.name;
    out.scene.materials = s.materials;
    out.scene.bounds = s.bounds;
    std::map<int, MaterialTexture> heights;  // decoded once per image
    const std::vector<MeshPlan> plans = planMeshes(s, depthUv, maxTriangles, heights);
    auto planOf = [&](const scene::Mesh* mesh) -> const MeshPlan* {
        for (const auto& p : plans)
            if (p.mesh == mesh) return &p;
        return nullptr;
    };
    // The meshes left flat keep their triangles and vertices as they are.
    out.scene.vertices = s.vertices;
    out.scene.colors = s.colors;
    for (const auto& mesh : s.meshes) {
        if (planOf(&mesh)) continue;
        scene::Mesh kept{
            std::uint32_t(out.scene.indices.size()), mesh.indexCount, mesh.material, {}};
        out.scene.indices.insert(out.scene.indices.end(), s.indices.begin() + mesh.firstIndex,
                                 s.indices.begin() + mesh.firstIndex + mesh.indexCount);
        out.scene.meshes.push_back(kept);
    }
    out.displaced.assign(out.scene.indices.size() / 3, 0);
    std::size_t microTriangles = 0, microVertices = 0;  // reserved: no doubling at millions
    for (const auto& p : plans) {
        const std::size_t n = std::size_t(p.segments);
        microTriangles += n * n * p.triangles;
        microVertices += (n + 1) * (n + 2) / 2 * p.triangles;
    }
    out.scene.indices.reserve(out.scene.indices.size() + 3 * microTriangles);
    out.scene.vertices.reserve(out.scene.vertices.size() + microVertices);
    if (!out.scene.colors.empty())
        out.scene.colors.reserve(out.scene.colors.size() + microVertices);
    for (const auto& p : plans) {
        const int n = p.segments;
        scene::Mesh micro{std::uint32_t(out.scene.indices.size()), 0, p.mesh->material, {}};
        for (std::uint32_t i = p.mesh->firstIndex; i + 2 < p.mesh->firstIndex + p.mesh->indexCount;
             i += 3)
            appendMicroTriangles(s, p, i, out);
        micro.indexCount = std::uint32_t(out.scene.indices.size()) - micro.firstIndex;
        out.scene.meshes.push_back(micro);
        out.displaced.resize(out.scene.indices.size() / 3, 1);
        ++out.stats.meshes;
        out.stats.triangles += micro.indexCount / 3;
        out.stats.texelsPerSegment =
            std::max(out.stats.texelsPerSegment, p.needed / kReliefSegmentsPerTexel / n);
        if (n < std::ceil(p.needed * (1.0 - 1e-6))) out.stats.clamped = true;
    }
    return out;
}

}  // namespace bodhi::accuracy
