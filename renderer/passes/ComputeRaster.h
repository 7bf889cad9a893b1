#pragma once
// Triangles rasterised by compute shaders (vis_raster.comp): an H100/H200 is a compute chip with
// few raster units, and the hardware raster of 202k triangles cost 3.1 ms at 1080p (G-buffer) and
// 5.3 ms for the shadow map whatever its size: bound by triangles, not texels.
//
// Reads: the scene's vertex and index buffers. Writes, after clearing it, one of
//  - a visibility buffer, per pixel (triangle id, ordered depth) as two uints: one 64-bit
//    atomicMin where GL_NV_shader_atomic_int64 exists, else two passes (32-bit depth, then the id
//    where the depth matches) so that Mesa llvmpipe runs and tests the same path;
//  - a depth buffer (shadow map), one ordered-depth uint per texel.
// Empty entries hold kVisEmpty.
#include <cstddef>
#include <string>

#include <glm/glm.hpp>

#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {

class ComputeRaster {
public:
    enum class Target { Visibility, Depth };

    /// Compiles the programs; `allow64` false forces the portable two-pass path (tests).
    explicit ComputeRaster(bool allow64 = true);
    bool atomic64() const { return mAtomic64; }
    /// The source of the 64-bit atomic variant (small or big pass) as the driver gets it: Mesa
    /// llvmpipe cannot build it, so tests check it with a second compiler (glslang).
    static std::string atomic64Source(bool small);
    static std::size_t bytesFor(Target target, int width, int height);

    /// Clears `buffer` and rasterises the triangles `ranges` of `scene` seen through `viewProj`
    /// into it. Stored depth = ndc z * depthMap.x + depthMap.y. cullSingleSided drops the back
    /// faces of single-sided ranges as GL_CULL_FACE does. Alpha-tested ranges run one at a time
    /// with their material bound (the cut-out needs its texture).
    void rasterize(const SceneGpu& scene, const std::vector<TriangleRange>& ranges,
                   const glm::mat4& viewProj, int width, int height, Target target,
                   glm::vec2 depthMap, bool cullSingleSided, gl::Buffer& buffer);

private:
    struct Variant {
        gl::Program small, big;
    };
    void run(Variant& v, const SceneGpu& scene, const std::vector<TriangleRange>& ranges,
             bool cullSingleSided, gpu::RasterUniforms& u);
    /// Small-triangle dispatches of `ranges` (one each), then the big ones they listed.
    void batch(Variant& v, const std::vector<const TriangleRange*>& ranges, bool cull,
               gpu::RasterUniforms& u);

    bool mAtomic64 = false;
    gl::Program mClear;
    Variant mVis64, mVis32, mDepth;
    gl::Buffer mUbo, mBigTris;
};

}  // namespace bodhi::render
