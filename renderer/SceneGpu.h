#pragma once
// The scene on the GPU: one interleaved vertex buffer, one index buffer, per-material textures and
// uniform blocks. draw() issues one call per mesh; the caller has bound the program.
#include <vector>

#include "renderer/gl/Gl.h"
#include "renderer/scene/Lod.h"
#include "renderer/scene/Scene.h"

namespace bodhi::render {

/// A run of triangles in the index buffer (triangle ids first .. first + count - 1), all of one
/// material: whether its back faces are culled (glTF doubleSided false) and whether it needs the
/// alpha test (MASK, BLEND).
struct TriangleRange {
    std::uint32_t first = 0, count = 0;
    std::size_t material = 0;
    bool singleSided = false, alphaTested = false;
};

/// What a draw() is for: the G-buffer (materials, back faces of single-sided meshes culled) or the
/// shadow map (materials for the alpha test only, no culling: a single-sided wall still casts).
enum class DrawPass { GBuffer, Shadow };
/// Which meshes a draw() covers: the opaque ones or the alpha-tested ones (each set has its own
/// program: only the second may discard).
enum class DrawSet { Opaque, AlphaTested };

class SceneGpu {
public:
    /// maxAnisotropy: the material textures' anisotropic filtering limit (1: off).
    explicit SceneGpu(const scene::Scene& scene, float maxAnisotropy = 8.0f);
    /// One draw call per mesh with its material bound. `levels`: one level of detail per mesh
    /// (from lodLevels); empty: full detail.
    void draw(DrawPass pass, DrawSet set, const std::vector<int>& levels = {}) const;
    bool hasAlphaTested() const { return mAlphaTested; }
    /// Per mesh, the level of detail for `view` (targetPixels <= 0: all full detail).
    std::vector<int> lodLevels(const scene::LodView& view, float targetPixels) const;
    /// The triangles `levels` selects, one range per mesh.
    std::vector<TriangleRange> ranges(const std::vector<int>& levels) const;
    /// Binds material `i`'s block and textures at the units gbuffer_surface.glsl reads.
    void bindMaterial(std::size_t i) const;
    std::size_t materialCount() const { return mMaterials.size(); }
    /// Whether any material is emissive or has an occlusion texture: only then does the G-buffer
    /// write (and the composite read) its emissive/occlusion target.
    bool hasEmissiveOrOcclusion() const { return mEmissiveOrOcclusion; }
    /// COLOR_0, RGBA16 unorm per vertex, for the compute paths (a one-vertex dummy without).
    const gl::Buffer& colorBuffer() const { return mColors; }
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
        // Indices into mTextures (the scene's images, then the 1x1 defaults).
        std::size_t albedo = 0, normal = 0, height = 0, metalRough = 0, occlusion = 0, emissive = 0;
        // Indices into mSamplers, one per texture above (glTF samplers[]).
        std::size_t albedoSampler = 0, normalSampler = 0, heightSampler = 0, metalRoughSampler = 0,
                    occlusionSampler = 0, emissiveSampler = 0;
        bool singleSided = false, alphaTested = false;
    };
    gl::VertexArray mVao{};
    gl::Buffer mVbo{}, mIbo{}, mTriMaterial{}, mColors{};
    bool mEmissiveOrOcclusion = false, mAlphaTested = false;
    std::vector<gl::Texture> mTextures;
    std::vector<scene::Sampler> mSamplerKeys;  ///< what each of mSamplers does
    std::vector<gl::Sampler> mSamplers;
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
