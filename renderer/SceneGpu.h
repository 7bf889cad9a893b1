#pragma once
// The scene on the GPU: one interleaved vertex buffer, one index buffer, per-material textures and
// uniform blocks. draw() issues one call per mesh; the caller has bound the program.
#include <vector>

#include "renderer/gl/Gl.h"
#include "renderer/scene/Lod.h"
#include "renderer/scene/Scene.h"

namespace bodhi::render {

/// A run of triangles in the index buffer (triangle ids first .. first + count - 1).
struct TriangleRange {
    std::uint32_t first = 0, count = 0;
};

class SceneGpu {
public:
    /// maxAnisotropy: the material textures' anisotropic filtering limit (1: off).
    explicit SceneGpu(const scene::Scene& scene, float maxAnisotropy = 8.0f);
    /// withMaterials = false: positions only (shadow pass), no texture or UBO binds. `levels`:
    /// one level of detail per mesh (from lodLevels); empty: full detail.
    void draw(bool withMaterials, const std::vector<int>& levels = {}) const;
    /// Per mesh, the level of detail for `view` (targetPixels <= 0: all full detail).
    std::vector<int> lodLevels(const scene::LodView& view, float targetPixels) const;
    /// The triangles `levels` selects, one range per mesh.
    std::vector<TriangleRange> ranges(const std::vector<int>& levels) const;
    /// Binds material `i`'s block and textures at the units gbuffer_surface.glsl reads.
    void bindMaterial(std::size_t i) const;
    std::size_t materialCount() const { return mMaterials.size(); }
    /// The buffers the compute raster reads as storage: vertices (scene::Vertex, 12 floats),
    /// indices (3 per triangle) and one material index per triangle.
    const gl::Buffer& vertexBuffer() const { return mVbo; }
    const gl::Buffer& indexBuffer() const { return mIbo; }
    const gl::Buffer& triangleMaterials() const { return mTriMaterial; }
    const scene::Bounds& bounds() const { return mBounds; }
    const scene::Bounds& focusBounds() const { return mFocus; }
    /// Triangles of the full-detail meshes (what the scene is; levels of detail not counted).
    std::size_t triangles() const { return mTriangles; }
    /// Triangles in the index buffer, levels of detail included (triangle ids run below this).
    std::size_t indexedTriangles() const { return mIndexedTriangles; }
    /// Unique per upload (never reused, unlike an address): keys caches of scene-derived buffers.
    std::uint64_t generation() const { return mGeneration; }

private:
    struct MaterialGpu {
        gl::Buffer ubo{};
        GLuint albedo = 0, normal = 0, height = 0;  // views into mTextures (owned there)
    };
    gl::VertexArray mVao{};
    gl::Buffer mVbo{}, mIbo{}, mTriMaterial{};
    std::vector<gl::Texture> mTextures;
    gl::Texture mWhite{}, mFlatNormal{};
    std::vector<MaterialGpu> mMaterials;
    std::vector<scene::Mesh> mMeshes;
    scene::Bounds mBounds, mFocus;
    std::size_t mTriangles = 0, mIndexedTriangles = 0;
    struct Sphere {
        glm::vec3 centre{0.0f};
        float radius = 0.0f;
    };
    std::vector<Sphere> mMeshBounds;
    std::uint64_t mGeneration = 0;
};

}  // namespace bodhi::render
