#include "renderer/scene/Lod.h"

#include <algorithm>
#include <cmath>

#include <meshoptimizer.h>

namespace bodhi::scene {

void buildLods(Scene& s, const LodOptions& o) {
    std::vector<std::uint32_t> extra;  // appended after the existing indices
    const std::size_t base = s.indices.size();
    for (auto& m : s.meshes) {
        m.lods.clear();
        m.lods.push_back({m.firstIndex, m.indexCount, 0.0f});
        if (m.indexCount / 3 < o.minTriangles) continue;
        std::vector<std::uint32_t> src(s.indices.begin() + m.firstIndex,
                                       s.indices.begin() + m.firstIndex + m.indexCount);
        // The error meshoptimizer reports is relative to the mesh's extent.
        const float scale =
            meshopt_simplifyScale(&s.vertices[0].position.x, s.vertices.size(), sizeof(Vertex));
        for (int level = 1; level <= o.maxLevels; ++level) {
            std::size_t target = std::size_t(double(src.size()) * o.ratio) / 3 * 3;
            if (target / 3 < o.minTriangles / 4) break;
            std::vector<std::uint32_t> dst(src.size());
            float err = 0.0f;
            std::size_t n = meshopt_simplify(
                dst.data(), src.data(), src.size(), &s.vertices[0].position.x, s.vertices.size(),
                sizeof(Vertex), target, 1e-1f, meshopt_SimplifyLockBorder, &err);
            if (n == 0 || n > src.size() * 9 / 10) break;  // no real progress: stop here
            dst.resize(n);
            MeshLod lod;
            lod.firstIndex = static_cast<std::uint32_t>(base + extra.size());
            lod.indexCount = static_cast<std::uint32_t>(n);
            lod.error = std::max(err * scale, m.lods.back().error);
            extra.insert(extra.end(), dst.begin(), dst.end());
            m.lods.push_back(lod);
            src = std::move(dst);
        }
    }
    s.indices.insert(s.indices.end(), extra.begin(), extra.end());
}

int chooseLod(const Mesh& m, glm::vec3 centre, float radius, const LodView& v, float targetPixels) {
    if (targetPixels <= 0.0f || m.lods.size() < 2) return 0;
    float ppu = v.pixelsPerUnit;  // pixels per scene unit at the mesh
    if (!v.orthographic) {
        float d = glm::length(centre - v.eye);
        if (!(d > radius * 1.05f)) return 0;  // inside or touching the bounds: full detail
        ppu /= d;
    }
    if (!std::isfinite(ppu) || ppu <= 0.0f) return 0;
    // About half the triangles of a closed mesh face the view, over the projected disc.
    const float areaPx = 3.14159265f * (radius * ppu) * (radius * ppu);
    int best = 0;
    for (int l = 1; l < int(m.lods.size()); ++l) {
        float tris = float(m.lods[l].indexCount / 3) * 0.5f;
        bool smallEnough = areaPx / std::max(tris, 1.0f) <= targetPixels;
        bool accurate = m.lods[l].error * ppu <= 0.5f;
        if (smallEnough && accurate)
            best = l;
        else
            break;
    }
    return best;
}

}  // namespace bodhi::scene
