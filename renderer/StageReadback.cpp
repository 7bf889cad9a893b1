#include "renderer/StageReadback.h"

#include <algorithm>

#include "renderer/gl/Readback.h"
#include "renderer/shaders/ShadingMath.h"

namespace bodhi::render {

namespace {

void flipRows(std::vector<float>& buf, int w, int h) {
    const std::size_t row = std::size_t(w) * 4;
    for (int y = 0; y < h / 2; ++y)
        std::swap_ranges(buf.begin() + std::ptrdiff_t(y * row),
                         buf.begin() + std::ptrdiff_t((y + 1) * row),
                         buf.begin() + std::ptrdiff_t((h - 1 - y) * row));
}

}  // namespace

void readRawStage(const gl::Texture& raw, protocol::Stage stage, float n, float f,
                  protocol::StageImage& img) {
    const int w = raw.width(), h = raw.height();
    std::vector<float> buf(std::size_t(w) * h * 4, 0.0f);
    if (stage == protocol::Stage::Depth) {
        std::vector<float> d(std::size_t(w) * h);
        // D24S8 on the hardware path, R32F on the compute path.
        const GLenum fmt = raw.format() == GL_R32F ? GL_RED : GL_DEPTH_COMPONENT;
        gl::readTexture(raw, fmt, GL_FLOAT, d.data(), d.size() * sizeof(float));
        for (std::size_t i = 0; i < d.size(); ++i) {
            buf[i * 4] = d[i];
            buf[i * 4 + 1] = d[i] >= 1.0f ? f : gpu::linearDepthFromWindow(d[i], n, f);
            buf[i * 4 + 3] = 1;
        }
    } else {
        gl::readTexture(raw, GL_RGBA, GL_FLOAT, buf.data(), buf.size() * sizeof(float));
    }
    flipRows(buf, w, h);  // GL rows are bottom-up
    img.rgba32f = std::move(buf);
    img.rawWidth = w;
    img.rawHeight = h;
}

}  // namespace bodhi::render
