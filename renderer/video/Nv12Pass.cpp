#include "renderer/video/Nv12Pass.h"

#include <string>

#include "renderer/gpu/Shared.h"

namespace bodhi::render {
namespace {

/// codec/Yuv.h's constants as GLSL defines: one definition for both converters.
std::string yuvDefines() {
    namespace y = codec::yuv;
    auto f = [](const char* name, float v) {
        return "#define " + std::string(name) + " " + std::to_string(v) + "\n";
    };
    return f("YUV_KR", y::kKr) + f("YUV_KB", y::kKb) + f("YUV_LUMA_OFFSET", y::kLumaOffset) +
           f("YUV_LUMA_SCALE", y::kLumaScale) + f("YUV_CHROMA_OFFSET", y::kChromaOffset) +
           f("YUV_CHROMA_SCALE", y::kChromaScale);
}

}  // namespace

Nv12Pass::Nv12Pass() : mProgram(gl::Program::compute("nv12.comp", yuvDefines())) {}

void Nv12Pass::run(const gl::Texture& source, const gl::ReadbackBuffer& out) {
    const int w = source.width(), h = source.height();
    const auto l = layout(w, h);
    if (!codec::yuv::fits420(w, h)) throw gl::GlError("NV12 needs an even width and height");
    if (out.size() < l.bytes()) throw gl::GlError("NV12 output buffer too small");
    mProgram.use();
    mProgram.setInt("uWidth", w);
    mProgram.setInt("uHeight", h);
    mProgram.setInt("uStrideWords", l.stride / 4);
    gl::bindStorage(gpu::kSsboNv12Out, out);
    gl::bindTexture(gpu::kTexInput, source);
    gl::dispatch(mProgram, (l.stride / 4 + 7) / 8, (h / 2 + 7) / 8);
    gl::barrierForMappedReads();
}

}  // namespace bodhi::render
