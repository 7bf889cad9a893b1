#include "renderer/passes/ShadowMomentsPass.h"

namespace bodhi::render {

ShadowMomentsPass::ShadowMomentsPass()
    : mProgram(gl::Program::graphics("shadow_moments.vert", "shadow_moments.frag")) {}

void ShadowMomentsPass::resize(int size) {
    if (mMoments && mMoments.width() == size) return;
    mMoments = gl::Texture::create2D(GL_RG32F, size, size);
    mMoments.setFilter(GL_LINEAR, GL_LINEAR);
    mDepth = gl::Texture::create2D(GL_DEPTH_COMPONENT32F, size, size);
    mFbo = gl::Framebuffer::create();
    mFbo.attach(GL_COLOR_ATTACHMENT0, mMoments);
    mFbo.attach(GL_DEPTH_ATTACHMENT, mDepth);
    mFbo.finish(1, "shadow_moments");
}

void ShadowMomentsPass::execute(const SceneGpu& scene) {
    glBindFramebuffer(GL_FRAMEBUFFER, mFbo.get());
    glViewport(0, 0, mMoments.width(), mMoments.height());
    const float far[4] = {1, 1, 0, 0};  // empty texels: an occluder at the far end, fully lit
    glClearNamedFramebufferfv(mFbo.get(), GL_COLOR, 0, far);
    glClearNamedFramebufferfv(mFbo.get(), GL_DEPTH, 0, far);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    mProgram.use();
    scene.draw(false);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace bodhi::render
