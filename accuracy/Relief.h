#pragma once
// The truth of relief mapping: a height-mapped surface traced as the displaced geometry that
// relief (parallax) mapping approximates, so the path tracer sees what the renderer's UV shift
// cannot draw: silhouettes, relief that hides relief at grazing views, and shadows the relief
// casts on itself.
//
// The surface. Bodhi's height map h (1 at the surface, 0 deepest) is a field below the surface,
// `quality.parallax_scale` deep in units of the material's uv (after its uv scale), the same
// units the tangent-space view ray moves in. A surface whose uv runs L world units per uv unit is
// therefore carved (1 - h) x scale x L deep along its normal; L is the mesh's own, the square root
// of its world area over its uv area (a uniform mapping: the default scene's ground, 1.5).
//
// The mesh. Each triangle of a height-mapped mesh is split into an n x n grid of micro-triangles
// (n per mesh, from its densest triangle: two micro-edges a height-map texel), each vertex moved
// along the interpolated vertex normal by its depth, with the displaced surface's normal (from
// the height map's gradient) as its normal. The height is the bilinear height-map sample; with
// vertices at texel centres and edges, the piecewise-linear surface between them follows the
// bilinear one (exactly along the texel rows of an axis-aligned mapping), so a step in the map is
// a wall one texel wide, as the renderer's bilinear lookups see it (at one micro-edge a texel it
// would be two texels wide, and a slope that shadows less). Vertices a mesh shares
// come out at the same point from every triangle (the same weights in the same sums), so the
// micro-mesh has no cracks where the mesh had none; at uv seams it may. A scene that would need
// more than kMaxReliefTriangles is coarsened (stats say by how much), never refused, so the cost
// is bounded (about 100 bytes a micro-triangle with Embree's tree).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "renderer/scene/Scene.h"

namespace bodhi::accuracy {

/// Micro-edges a height-map texel.
inline constexpr int kReliefSegmentsPerTexel = 2;
/// At most this many micro-triangles in all: the default scene's ground, 1024 texels a side,
/// would need 2 x 2048^2 and gets 2 x 1448^2 (0.71 texels a micro-edge; at 0.5 the default
/// frame's score moves by 0.0013 SSIM, docs/accuracy.md), tessellated and built in about 5 s on 2
/// cores (`bodhi reference` then peaks near 1.2 GB).
inline constexpr std::size_t kMaxReliefTriangles = std::size_t(1) << 22;
/// At most this many segments along a triangle's edge.
inline constexpr int kMaxReliefSegments = 4096;

struct ReliefStats {
    std::size_t meshes = 0;     ///< height-mapped meshes displaced
    std::size_t triangles = 0;  ///< micro-triangles they became
    /// The coarsest micro-edge in height-map texels: about 1 / kReliefSegmentsPerTexel, more
    /// where the budget coarsened.
    double texelsPerSegment = 0.0;
    bool clamped = false;  ///< the budget (or kMaxReliefSegments) coarsened a mesh
};

struct ReliefScene {
    /// The scene's triangles with every height-mapped mesh replaced by its displaced micro-mesh
    /// (no images: materials index the original scene's).
    scene::Scene scene;
    /// Per triangle of `scene`: 1 where it is a displaced micro-triangle.
    std::vector<std::uint8_t> displaced;
    ReliefStats stats;
};

/// Whether `scene` has a mesh whose material has a height map.
bool hasHeightFields(const scene::Scene& scene);

/// `scene` with its height fields displaced `depthUv` (quality.parallax_scale) deep; depthUv <= 0
/// displaces nothing. `maxTriangles` bounds the micro-triangles (tests use small budgets).
ReliefScene displaceHeightFields(const scene::Scene& scene, float depthUv,
                                 std::size_t maxTriangles = kMaxReliefTriangles);

}  // namespace bodhi::accuracy
