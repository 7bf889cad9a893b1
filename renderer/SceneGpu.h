#pragma once
// The scene on the GPU: one interleaved vertex buffer, one index buffer, per-material textures and
// uniform blocks. draw() issues one call per mesh; the caller has bound the program.
#include <vector>

#include "renderer/gl/Gl.h"
#include "renderer/scene/Scene.h"

namespace bodhi::render {

class SceneGpu {
public:
    /// maxAnisotropy: the material textures' anisotropic filtering limit (1: off).
    explicit SceneGpu(const scene::Scene& scene, float maxAnisotropy = 8.0f);
    /// withMaterials = false: positions only (shadow pass), no texture or UBO binds.
    void draw(bool withMaterials) const;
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
    std::size_t triangles() const { return mTriangles; }
    /// Unique per upload (never reused, unlike an address): keys caches of scene-derived buffers.
    std::uint64_t generation() const { return mGeneration; }

private:
    struct MaterialGpu {
        gl::Buffer ubo{gl::NoCreate};
        GLuint albedo = 0, normal = 0, height = 0;  // views into mTextures (owned there)
    };
    gl::VertexArray mVao{gl::NoCreate};
    gl::Buffer mVbo{gl::NoCreate}, mIbo{gl::NoCreate}, mTriMaterial{gl::NoCreate};
    std::vector<gl::Texture> mTextures;
    gl::Texture mWhite{gl::NoCreate}, mFlatNormal{gl::NoCreate};
    std::vector<MaterialGpu> mMaterials;
    std::vector<scene::Mesh> mMeshes;
    scene::Bounds mBounds, mFocus;
    std::size_t mTriangles = 0;
    std::uint64_t mGeneration = 0;
};

}  // namespace bodhi::render
