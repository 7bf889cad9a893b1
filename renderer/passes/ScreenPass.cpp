#include "renderer/passes/ScreenPass.h"

#include "renderer/gpu/Shared.h"

namespace bodhi::render {

ScreenPass::ScreenPass(const PassInfo& row)
    : mName(row.name),
      mFile(row.shader),
      mFormat(resourceInfo(row.writes.first()).format),
      mTopDown(resourceInfo(row.writes.first()).topDown) {
    program(true);  // the default variant now: set-up errors surface at start, not mid-frame
}

gl::Program& ScreenPass::program(bool compute) {
    gl::Program& p = compute ? mCompute : mFragment;
    if (!p) {
        std::string defs = compute ? "#define BODHI_COMPUTE\n" : "#define BODHI_FRAGMENT\n";
        defs += std::string("#define BODHI_OUT_FORMAT ") +
                (mFormat == Format::Rgba8 ? "rgba8" : "rgba16f") + "\n";
        if (mTopDown) defs += "#define BODHI_FLIP_OUT\n";
        p = compute ? gl::Program::compute(mFile, defs)
                    : gl::Program::graphics("fullscreen.vert", mFile, defs);
    }
    return p;
}

void ScreenPass::record(const PassContext& ctx) {
    const bool compute = ctx.facts.computePasses;
    const gl::Texture& out = ctx.target->texture;
    gl::Program& p = program(compute);
    for (const auto& [name, value] : mInts) p.setInt(name, value);
    if (compute) {
        gl::bindImage(gpu::kImgOut, out, GL_WRITE_ONLY);
        gl::dispatchUnordered(p, (out.width() + gpu::kGroupSize - 1) / gpu::kGroupSize,
                              (out.height() + gpu::kGroupSize - 1) / gpu::kGroupSize);
    } else {
        if (!mVao) mVao = gl::VertexArray::create();
        gl::drawFullScreenTriangle(p, ctx.target->fbo, mVao, out.width(), out.height());
    }
}

}  // namespace bodhi::render
