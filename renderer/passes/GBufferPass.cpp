#include "renderer/passes/GBufferPass.h"

namespace bodhi::render {

GBufferPass::GBufferPass() : mProgram(gl::Program::graphics("gbuffer.vert", "gbuffer.frag")) {}

void GBufferPass::resize(int width, int height) {
    if (mDepth && mDepth.width() == width && mDepth.height() == height) return;
    mDepth = gl::Texture::create2D(GL_DEPTH24_STENCIL8, width, height);
    mDepth.setFilter(GL_NEAREST, GL_NEAREST);
    mNormals = gl::Texture::create2D(GL_RGBA16F, width, height);
    mAlbedo = gl::Texture::create2D(GL_RGBA16F, width, height);
    mFbo = gl::Framebuffer::create();
    mFbo.attach(GL_COLOR_ATTACHMENT0, mNormals);
    mFbo.attach(GL_COLOR_ATTACHMENT1, mAlbedo);
    mFbo.attach(GL_DEPTH_STENCIL_ATTACHMENT, mDepth);
    mFbo.finish(2, "gbuffer");
}

void GBufferPass::execute(const SceneGpu& scene) {
    glBindFramebuffer(GL_FRAMEBUFFER, mFbo.get());
    glViewport(0, 0, mDepth.width(), mDepth.height());
    const float zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferfv(mFbo.get(), GL_COLOR, 0, zero);
    glClearNamedFramebufferfv(mFbo.get(), GL_COLOR, 1, zero);
    glClearNamedFramebufferfi(mFbo.get(), GL_DEPTH_STENCIL, 0, 1.0f, 0);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);  // scanned meshes are not reliably closed or consistently wound
    mProgram.use();
    scene.draw(true);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace bodhi::render
