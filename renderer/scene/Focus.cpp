// What the default camera frames: every drawn instance, except a backdrop (a flat mesh whose
// footprint holds everything else: a ground plane), so a model on a ground fills the frame.
#include <algorithm>

#include "renderer/scene/Scene.h"

namespace bodhi::scene {

Bounds focusBounds(const Scene& s) {
    std::vector<Bounds> mesh(s.meshes.size());
    for (std::size_t m = 0; m < s.meshes.size(); ++m)
        for (std::uint32_t i = 0; i < s.meshes[m].indexCount; ++i)
            mesh[m].add(s.vertices[s.indices[s.meshes[m].firstIndex + i]].position);
    auto backdrop = [&](std::size_t m) {
        const glm::vec3 e = mesh[m].max - mesh[m].min;
        const int flat = e.x <= e.y && e.x <= e.z ? 0 : e.y <= e.z ? 1 : 2;
        if (e[flat] > 1e-3f * std::max({e.x, e.y, e.z})) return false;
        for (std::size_t o = 0; o < mesh.size(); ++o) {
            if (o == m || !mesh[o].valid()) continue;
            for (int a = 0; a < 3; ++a)
                if (a != flat &&
                    (mesh[o].min[a] < mesh[m].min[a] || mesh[o].max[a] > mesh[m].max[a]))
                    return false;
        }
        return mesh.size() > 1;
    };
    Bounds focus;
    for (std::size_t m = 0; m < mesh.size(); ++m)
        if (mesh[m].valid() && !backdrop(m)) {
            focus.add(mesh[m].min);
            focus.add(mesh[m].max);
        }
    return focus.valid() ? focus : s.bounds;
}

}  // namespace bodhi::scene
