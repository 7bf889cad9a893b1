#pragma once
// Stages 1-2: the G-buffer. Writes depth (window z/w: D24S8 on the hardware path as the original
// demo, R32F on the compute path), normals (RGBA16F: world normal after normal + relief mapping,
// w roughness), albedo (RGBA16F: rgb base colour, a metallic and F0 in one value,
// encodeSpecular()) and, only for scenes with emissive or occlusion, emissive (RGBA16F: rgb
// emitted radiance, a material occlusion): 20 bytes a pixel as before for the rest.
// Back faces of single-sided (glTF) meshes are culled; alpha-tested ones are cut out.
//
// Two paths write the same targets from the same material code (gbuffer_surface.glsl):
//  - hardware: gbuffer.vert/.frag through the raster units;
//  - compute: ComputeRaster fills a visibility buffer, gbuffer_resolve.comp reconstructs each
//    pixel's attributes from its triangle, one dispatch per material.
#include <glm/glm.hpp>

#include "renderer/PassContext.h"
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/passes/ComputeRaster.h"

namespace bodhi::render {

class GBufferPass final : public RecordedPass {
public:
    GBufferPass();
    void resize(const PassContext& ctx) override { resize(ctx.width, ctx.height); }
    /// The compute rasteriser's path or the raster units', as the frame says.
    void record(const PassContext& ctx) override;
    const gl::Texture* target(Resource r) const override;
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
    const gl::Texture& emissive() const { return mEmissive; }

private:
    gl::Program mProgram, mProgramAlpha;
    gl::Program mResolve;
    gl::Texture mDepth{}, mDepthR32{}, mNormals{}, mAlbedo{}, mEmissive{};
    gl::Framebuffer mFbo{};
    gl::Buffer mVis{};
    bool mComputeLast = false;
};

}  // namespace bodhi::render
