#include "renderer/passes/ScreenPass.h"

#include "renderer/shaders/Shared.h"

namespace bodhi::render {

ScreenPass::ScreenPass(std::string name, std::string file, GLenum outFormat, bool flipOut)
    : mName(std::move(name)), mFile(std::move(file)), mFormat(outFormat), mFlip(flipOut) {
    program(
        true);  // compile the default variant now: set-up errors surface at start, not mid-frame
}

gl::Program& ScreenPass::program(bool compute) {
    gl::Program& p = compute ? mCompute : mFragment;
    if (!p) {
        std::string defs = compute ? "#define BODHI_COMPUTE\n" : "#define BODHI_FRAGMENT\n";
        defs += std::string("#define BODHI_OUT_FORMAT ") +
                (mFormat == GL_RGBA8 ? "rgba8" : "rgba16f") + "\n";
        if (mFlip) defs += "#define BODHI_FLIP_OUT\n";
        p = compute ? gl::Program::compute(mFile, defs)
                    : gl::Program::graphics("fullscreen.vert", mFile, defs);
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
    gl::label(mOut, mName);
    gl::label(mFbo, mName);
}

void ScreenPass::execute(bool compute) {
    gl::Program& p = program(compute);
    for (const auto& [name, value] : mInts) p.setInt(name, value);
    if (compute) {
        gl::bindImage(gpu::kImgOut, mOut, GL_WRITE_ONLY);
        // No barrier here: the caller orders passes by what they read (Pipeline::execute).
        gl::dispatchUnordered(p, (mOut.width() + gpu::kGroupSize - 1) / gpu::kGroupSize,
                              (mOut.height() + gpu::kGroupSize - 1) / gpu::kGroupSize);
    } else {
        if (!mVao) mVao = gl::VertexArray::create();
        gl::drawFullScreenTriangle(p, mFbo, mVao, mOut.width(), mOut.height());
    }
}

}  // namespace bodhi::render
