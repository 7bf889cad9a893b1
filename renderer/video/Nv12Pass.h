#pragma once
// The final stage converted to NV12 on the GPU for the H.264 encoders (nv12.comp): 3.1 MB a
// 1080p frame crosses the bus instead of 8.3 MB of RGBA8, and the encode thread gets the planes
// it codes without a conversion of its own. Reads an RGBA8 view (rows top-down); writes
// codec::yuv::Nv12Layout into a ReadbackBuffer.
#include "codec/Yuv.h"
#include "renderer/gl/Readback.h"

namespace bodhi::render {

class Nv12Pass {
public:
    /// Compiles nv12.comp; throws gl::GlError (the server then converts on the CPU).
    Nv12Pass();
    static codec::yuv::Nv12Layout layout(int width, int height) {
        return codec::yuv::Nv12Layout::of(width, height);
    }
    /// Queues the conversion of `source` (even width and height) into `out` (at least
    /// layout().bytes()). Read `out` after a fence behind this has signalled.
    void run(const gl::Texture& source, const gl::ReadbackBuffer& out);

private:
    gl::Program mProgram;
};

}  // namespace bodhi::render
