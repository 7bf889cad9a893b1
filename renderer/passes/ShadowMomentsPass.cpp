#include "renderer/passes/ShadowMomentsPass.h"

#include "renderer/gpu/ShadingMath.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {

namespace {
bool fourMoments(const gpu::FrameUniforms& u) {
    return u.shadowFilter > 0.5f;  // EVSM
}
}  // namespace

void ShadowMomentsPass::resize(const PassContext& ctx) {
    resize(ctx.frame.quality.shadowMapSize, fourMoments(ctx.frame.setup.uniforms));
}

ShadowMomentsPass::Key ShadowMomentsPass::key(const PassContext& ctx) {
    const gpu::FrameUniforms& u = ctx.frame.setup.uniforms;
    const float exponent = fourMoments(u) ? u.evsmExponent : 0.0f;
    return {ctx.frame.scene.generation(),
            ctx.frame.quality.shadowMapSize,
            u.shadowFilter,
            exponent,
            u.lightViewProj,
            ctx.facts.computeRaster,
            ctx.lightLevels};
}

void ShadowMomentsPass::record(const PassContext& ctx) {
    const FrameSetup& s = ctx.frame.setup;
    if (ctx.facts.computeRaster) {
        executeCompute(ctx.frame.scene, ctx.lightLevels, s.uniforms.lightViewProj, s.shadowDepthMap,
                       ctx.raster);
    } else {
        // A texel no occluder covers: the moments of the far end of the light's range (lit).
        const gpu::FrameUniforms& u = s.uniforms;
        execute(ctx.frame.scene, ctx.lightLevels,
                gpu::shadowMomentsFromDepth(1.0f, 0.0f, 0.0f, u.shadowFilter, u.evsmExponent));
    }
}

ShadowMomentsPass::ShadowMomentsPass()
    : mProgram(gl::Program::graphics("shadow_moments.vert", "shadow_moments.frag")),
      mProgramAlpha(gl::Program::graphics("shadow_moments.vert", "shadow_moments.frag",
                                          "#define BODHI_ALPHA_TEST\n")),
      mResolve(gl::Program::compute("shadow_moments_resolve.comp")),
      mResolve4(gl::Program::compute("shadow_moments_resolve.comp", "#define BODHI_MOMENTS4\n")) {}

void ShadowMomentsPass::resize(int size, bool fourMoments) {
    const GLenum format = fourMoments ? GL_RGBA32F : GL_RG32F;
    if (mMoments && mMoments.width() == size && mMoments.format() == format) return;
    mMoments = gl::Texture::create2D(format, size, size);
    mMoments.setFilter(GL_LINEAR, GL_LINEAR);
    mDepth = gl::Texture::create2D(GL_DEPTH_COMPONENT32F, size, size);
    mFbo = gl::Framebuffer::create();
    mFbo.attach(GL_COLOR_ATTACHMENT0, mMoments);
    mFbo.attach(GL_DEPTH_ATTACHMENT, mDepth);
    mFbo.finish(1, "shadow_moments");
    gl::label(mMoments, "shadow_moments");
    gl::label(mDepth, "shadow_moments.depth");
    gl::label(mFbo, "shadow_moments");
}

void ShadowMomentsPass::execute(const SceneGpu& scene, const std::vector<int>& levels,
                                const glm::vec4& emptyMoments) {
    gl::beginDraw(mFbo, mMoments.width(), mMoments.height());
    const float far[4] = {emptyMoments.x, emptyMoments.y, emptyMoments.z, emptyMoments.w};
    mFbo.clearColor(0, far);
    mFbo.clearDepth(1.0f);
    mProgram.use();
    scene.draw(DrawPass::Shadow, DrawSet::Opaque, levels);
    if (scene.hasAlphaTested()) {
        mProgramAlpha.use();
        scene.draw(DrawPass::Shadow, DrawSet::AlphaTested, levels);
    }
    gl::endDraw();
}

void ShadowMomentsPass::executeCompute(const SceneGpu& scene, const std::vector<int>& levels,
                                       const glm::mat4& lightViewProj, glm::vec2 ndcToLinearDepth,
                                       ComputeRaster& raster) {
    const int n = mMoments.width();
    raster.rasterize(scene, scene.ranges(levels), lightViewProj, n, n, ComputeRaster::Target::Depth,
                     ndcToLinearDepth, false, mDepthBits);
    gl::bindStorage(gpu::kSsboVis, mDepthBits);
    gl::bindImage(gpu::kImgOut, mMoments, GL_WRITE_ONLY);
    gl::dispatch(mMoments.format() == GL_RGBA32F ? mResolve4 : mResolve,
                 (n + gpu::kGroupSize - 1) / gpu::kGroupSize,
                 (n + gpu::kGroupSize - 1) / gpu::kGroupSize);
}

}  // namespace bodhi::render
