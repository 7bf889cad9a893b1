#pragma once
// Levels of detail: model no more triangles than the pixels can show. buildLods() appends
// simplified index ranges (meshoptimizer, attribute-aware of position only) to each mesh;
// chooseLod() picks per mesh and view the coarsest level whose triangles still average at most
// a target area in pixels and whose geometric error projects under half a pixel. GL-free.
#include <glm/glm.hpp>

#include "renderer/scene/Scene.h"

namespace bodhi::scene {

struct LodOptions {
    int maxLevels = 6;   ///< levels beyond the mesh itself
    float ratio = 0.5f;  ///< each level keeps about this share of the previous one's triangles
    std::size_t minTriangles =
        2000;  ///< meshes smaller than this (and levels below it) are not simplified
};

/// Adds levels to every mesh with enough triangles; every mesh gets lods[0] = itself.
void buildLods(Scene& scene, const LodOptions& options = {});

/// How a view maps scene units to pixels near a point: perspective (eye, pixels per unit at unit
/// distance) or orthographic (pixels per unit everywhere).
struct LodView {
    glm::vec3 eye{0.0f};
    float pixelsPerUnit = 1.0f;  ///< perspective: (H / 2) / tan(fov / 2); ortho: N / extent
    bool orthographic = false;
};

/// The level for `mesh` (whose bounds are `centre`, `radius`) in `view`. targetPixels <= 0:
/// always the full mesh.
int chooseLod(const Mesh& mesh, glm::vec3 centre, float radius, const LodView& view,
              float targetPixels);

}  // namespace bodhi::scene
