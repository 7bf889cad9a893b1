#include "renderer/passes/SkyVisibilityPass.h"

namespace bodhi::render {

namespace {
gl::Texture depthArray(int size, int layers) {
    gl::Texture t = gl::Texture::create2DArray(GL_DEPTH_COMPONENT16, size, size, layers);
    t.setDepthCompare();
    gl::label(t, "sky_visibility");
    return t;
}
}  // namespace

SkyVisibilityPass::SkyVisibilityPass()
    : mProgram(gl::Program::graphics("sky_visibility.vert", "sky_visibility.frag")),
      mProgramAlpha(gl::Program::graphics("sky_visibility.vert", "sky_visibility.frag",
                                          "#define BODHI_ALPHA_TEST\n")),
      mMaps(depthArray(1, 1)),
      mFbo(gl::Framebuffer::create()) {
    gl::label(mFbo, "sky_visibility");
}

SkyVisibilityPass::Key SkyVisibilityPass::key(const PassContext& ctx) {
    const gpu::SkyOcclusionUniforms& so = ctx.frame.skyOcclusion;
    return {ctx.frame.scene.generation(), int(so.params.x), ctx.frame.quality.skyOcclusionSize,
            so.centreRadius};
}

void SkyVisibilityPass::record(const PassContext& ctx) {
    execute(ctx.frame.scene, int(ctx.frame.skyOcclusion.params.x),
            ctx.frame.quality.skyOcclusionSize);
}

void SkyVisibilityPass::execute(const SceneGpu& scene, int directions, int size) {
    if (mMaps.width() != size || mMaps.layers() != directions) mMaps = depthArray(size, directions);
    for (int k = 0; k < directions; ++k) {
        mFbo.attachLayer(GL_DEPTH_ATTACHMENT, mMaps, k);
        if (k == 0) mFbo.finish(0, "sky_visibility");
        gl::beginDraw(mFbo, size, size);
        mFbo.clearDepth(1.0f);
        mProgram.setInt("uLayer", k);
        mProgram.use();
        scene.draw(DrawPass::Shadow, DrawSet::Opaque);
        if (scene.hasAlphaTested()) {
            mProgramAlpha.setInt("uLayer", k);
            mProgramAlpha.use();
            scene.draw(DrawPass::Shadow, DrawSet::AlphaTested);
        }
        gl::endDraw();
    }
}

}  // namespace bodhi::render
