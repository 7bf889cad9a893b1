#pragma once
// Stages 1-2: the G-buffer. Writes depth (window z/w: D24S8 on the hardware path as the original
// demo, R32F on the compute path), normals (RGBA16F: world normal after normal + relief mapping,
// w roughness) and albedo (RGBA16F: rgb, a F0).
//
// Two paths write the same targets from the same material code (gbuffer_surface.glsl):
//  - hardware: gbuffer.vert/.frag through the raster units;
//  - compute: ComputeRaster fills a visibility buffer, gbuffer_resolve.comp reconstructs each
//    pixel's attributes from its triangle, one dispatch per material.
#include <glm/glm.hpp>

#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/passes/ComputeRaster.h"

namespace bodhi::render {

class GBufferPass {
public:
    GBufferPass();
    void resize(int width, int height);
    /// `levels`: the level of detail of each mesh (SceneGpu::lodLevels).
    void execute(const SceneGpu& scene, const std::vector<int>& levels);
    /// The compute path: `viewProj` as in the frame block (bound by the caller).
    void executeCompute(const SceneGpu& scene, const std::vector<int>& levels,
                        const glm::mat4& viewProj, ComputeRaster& raster);
    /// The depth target the last execute wrote.
    const gl::Texture& depth() const { return mComputeLast ? mDepthR32 : mDepth; }
    const gl::Texture& normals() const { return mNormals; }
    const gl::Texture& albedo() const { return mAlbedo; }

private:
    gl::Program mProgram;
    gl::Program mResolve;
    gl::Texture mDepth{}, mDepthR32{}, mNormals{},
        mAlbedo{};
    gl::Framebuffer mFbo{};
    gl::Buffer mVis{};
    bool mComputeLast = false;
};

}  // namespace bodhi::render
