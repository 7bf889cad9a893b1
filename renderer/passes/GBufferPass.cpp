#include "renderer/passes/GBufferPass.h"

#include <algorithm>

#include "renderer/gpu/Shared.h"

namespace bodhi::render {

GBufferPass::GBufferPass()
    : mProgram(gl::Program::graphics("gbuffer.vert", "gbuffer.frag")),
      mProgramAlpha(
          gl::Program::graphics("gbuffer.vert", "gbuffer.frag", "#define BODHI_ALPHA_TEST\n")),
      mResolve(gl::Program::compute("gbuffer_resolve.comp", "#define BODHI_COMPUTE_RESOLVE\n")) {}

void GBufferPass::resize(int width, int height) {
    if (mDepth && mDepth.width() == width && mDepth.height() == height) return;
    mDepth = gl::Texture::create2D(GL_DEPTH24_STENCIL8, width, height);
    mDepth.setFilter(GL_NEAREST, GL_NEAREST);
    mDepthR32 = gl::Texture::create2D(GL_R32F, width, height);
    mDepthR32.setFilter(GL_NEAREST, GL_NEAREST);
    mNormals = gl::Texture::create2D(GL_RGBA16F, width, height);
    mAlbedo = gl::Texture::create2D(GL_RGBA16F, width, height);
    mEmissive = gl::Texture::create2D(GL_RGBA16F, width, height);
    mFbo = gl::Framebuffer::create();
    mFbo.attach(GL_COLOR_ATTACHMENT0, mNormals);
    mFbo.attach(GL_COLOR_ATTACHMENT1, mAlbedo);
    mFbo.attach(GL_COLOR_ATTACHMENT2, mEmissive);
    mFbo.attach(GL_DEPTH_STENCIL_ATTACHMENT, mDepth);
    mFbo.finish(3, "gbuffer");
    gl::label(mDepth, "gbuffer.depth (raster)");
    gl::label(mDepthR32, "gbuffer.depth (compute)");
    gl::label(mNormals, "gbuffer.normals");
    gl::label(mAlbedo, "gbuffer.albedo");
    gl::label(mEmissive, "gbuffer.emissive");
    gl::label(mFbo, "gbuffer");
}

void GBufferPass::record(const PassContext& ctx) {
    if (ctx.facts.computeRaster)
        executeCompute(ctx.frame.scene, ctx.cameraLevels, ctx.frame.setup.uniforms.viewProj,
                       ctx.raster);
    else
        execute(ctx.frame.scene, ctx.cameraLevels);
}

const gl::Texture* GBufferPass::target(Resource r) const {
    switch (r) {
        case Resource::Depth:
            return &depth();
        case Resource::Normals:
            return &mNormals;
        case Resource::Albedo:
            return &mAlbedo;
        case Resource::Emissive:
            return &mEmissive;
        default:
            return nullptr;
    }
}

void GBufferPass::execute(const SceneGpu& scene, const std::vector<int>& levels) {
    mComputeLast = false;
    gl::beginDraw(mFbo, mDepth.width(), mDepth.height());
    // The emissive target costs bandwidth only for scenes that use it: otherwise it is no draw
    // buffer (its writes are dropped) and the composite does not read it.
    const bool emissive = scene.hasEmissiveOrOcclusion();
    mFbo.setDrawBuffers({true, true, emissive});
    const float zero[4] = {0, 0, 0, 0};
    mFbo.clearColor(0, zero);
    mFbo.clearColor(1, zero);
    if (emissive) mFbo.clearColor(2, zero);
    mFbo.clearDepthStencil(1.0f, 0);
    // Culling per mesh (draw()): glTF's doubleSided; Bodhi's scans (not reliably closed or
    // consistently wound) are double-sided.
    mProgram.use();
    scene.draw(DrawPass::GBuffer, DrawSet::Opaque, levels);
    if (scene.hasAlphaTested()) {
        mProgramAlpha.use();
        scene.draw(DrawPass::GBuffer, DrawSet::AlphaTested, levels);
    }
    gl::endDraw();
}

void GBufferPass::executeCompute(const SceneGpu& scene, const std::vector<int>& levels,
                                 const glm::mat4& viewProj, ComputeRaster& raster) {
    mComputeLast = true;
    const int w = mDepth.width(), h = mDepth.height();
    // Window depth, as the hardware path's D24S8 holds it; single-sided meshes culled, as there.
    raster.rasterize(scene, scene.ranges(levels), viewProj, w, h, ComputeRaster::Target::Visibility,
                     {0.5f, 0.5f}, true, mVis);
    gl::bindStorage(gpu::kSsboVis, mVis);
    gl::bindStorage(gpu::kSsboVertices, scene.vertexBuffer());
    gl::bindStorage(gpu::kSsboIndices, scene.indexBuffer());
    gl::bindStorage(gpu::kSsboTriMaterial, scene.triangleMaterials());
    gl::bindStorage(gpu::kSsboColors, scene.colorBuffer());
    gl::bindImage(gpu::kImgDepth, mDepthR32, GL_WRITE_ONLY);
    gl::bindImage(gpu::kImgNormals, mNormals, GL_WRITE_ONLY);
    gl::bindImage(gpu::kImgAlbedo, mAlbedo, GL_WRITE_ONLY);
    gl::bindImage(gpu::kImgEmissive, mEmissive, GL_WRITE_ONLY);
    const int gx = (w + gpu::kGroupSize - 1) / gpu::kGroupSize;
    const int gy = (h + gpu::kGroupSize - 1) / gpu::kGroupSize;
    // One dispatch per material: GL 4.5 cannot index samplers by a per-pixel value. The first
    // also writes the empty pixels. They write disjoint pixels and read only the visibility
    // buffer, so only the last waits for them all.
    const std::size_t materials = std::max<std::size_t>(scene.materialCount(), 1);
    for (std::size_t m = 0; m < materials; ++m) {
        if (m < scene.materialCount()) scene.bindMaterial(m);
        mResolve.setUint("uMaterial", static_cast<GLuint>(m));
        if (m + 1 < materials)
            gl::dispatchUnordered(mResolve, gx, gy);
        else
            gl::dispatch(mResolve, gx, gy);
    }
}

}  // namespace bodhi::render
