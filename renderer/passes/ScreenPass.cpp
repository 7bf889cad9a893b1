#include "renderer/passes/ScreenPass.h"

#include "renderer/shaders/Shared.h"

namespace bodhi::render {

ScreenPass::ScreenPass(std::string name, std::string file, GLenum outFormat, bool flipOut)
    : mName(std::move(name)), mFile(std::move(file)), mFormat(outFormat), mFlip(flipOut) {
    program(true);  // compile the default variant now: set-up errors surface at start, not mid-frame
}

gl::Program& ScreenPass::program(bool compute) {
    gl::Program& p = compute ? mCompute : mFragment;
    if (!p) {
        std::string defs = compute ? "#define BODHI_COMPUTE\n" : "#define BODHI_FRAGMENT\n";
        defs += std::string("#define BODHI_OUT_FORMAT ") + (mFormat == GL_RGBA8 ? "rgba8" : "rgba16f") + "\n";
        if (mFlip) defs += "#define BODHI_FLIP_OUT\n";
        p = compute ? gl::Program::compute(mFile, defs) : gl::Program::graphics("fullscreen.vert", mFile, defs);
    }
    return p;
}

void ScreenPass::resize(int width, int height) {
    if (mOut && mOut.width() == width && mOut.height() == height) return;
    mOut = gl::Texture::create2D(mFormat, width, height);
    mOut.setFilter(GL_LINEAR, GL_LINEAR);
    mFbo = gl::Framebuffer::create();
    mFbo.attach(GL_COLOR_ATTACHMENT0, mOut);
    mFbo.finish(1, mName);
}

void ScreenPass::execute(bool compute) {
    gl::Program& p = program(compute);
    p.use();
    for (const auto& [name, value] : mInts)
        glProgramUniform1i(p.get(), glGetUniformLocation(p.get(), name.c_str()), value);
    if (compute) {
        glBindImageTexture(gpu::kImgOut, mOut.get(), 0, GL_FALSE, 0, GL_WRITE_ONLY, mFormat);
        GLuint gx = static_cast<GLuint>((mOut.width() + gpu::kGroupSize - 1) / gpu::kGroupSize);
        GLuint gy = static_cast<GLuint>((mOut.height() + gpu::kGroupSize - 1) / gpu::kGroupSize);
        glDispatchCompute(gx, gy, 1);
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT |
                        GL_TEXTURE_UPDATE_BARRIER_BIT | GL_FRAMEBUFFER_BARRIER_BIT);
    } else {
        if (!mVao) mVao = gl::VertexArray::create();
        glBindFramebuffer(GL_FRAMEBUFFER, mFbo.get());
        glViewport(0, 0, mOut.width(), mOut.height());
        glDisable(GL_DEPTH_TEST);
        glBindVertexArray(mVao.get());
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }
}

}  // namespace bodhi::render
