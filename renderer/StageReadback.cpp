#include "renderer/StageReadback.h"

#include <algorithm>

#include "renderer/gl/Readback.h"
#include "renderer/gpu/ShadingMath.h"

namespace bodhi::render {

namespace {

void flipRows(std::vector<float>& buf, int w, int h) {
    const std::size_t row = std::size_t(w) * 4;
    for (int y = 0; y < h / 2; ++y)
        std::swap_ranges(buf.begin() + std::ptrdiff_t(y * row),
                         buf.begin() + std::ptrdiff_t((y + 1) * row),
                         buf.begin() + std::ptrdiff_t((h - 1 - y) * row));
}

// A k x k box filter (or the sample at the block's centre) of a top-down RGBA float image.
std::vector<float> downsample(const std::vector<float>& in, int w, int k, int ow, int oh,
                              bool nearest) {
    std::vector<float> out(std::size_t(ow) * oh * 4, 0.0f);
    for (int y = 0; y < oh; ++y)
        for (int x = 0; x < ow; ++x) {
            float* o = &out[(std::size_t(y) * ow + x) * 4];
            if (nearest) {
                const float* s = &in[(std::size_t(y * k + k / 2) * w + x * k + k / 2) * 4];
                std::copy(s, s + 4, o);
                continue;
            }
            for (int j = 0; j < k; ++j)
                for (int i = 0; i < k; ++i) {
                    const float* s = &in[(std::size_t(y * k + j) * w + x * k + i) * 4];
                    for (int c = 0; c < 4; ++c) o[c] += s[c];
                }
            for (int c = 0; c < 4; ++c) o[c] /= float(k * k);
        }
    return out;
}

}  // namespace

void readRawStage(const gl::Texture& raw, core::Stage stage, float n, float f,
                  core::StageImage& img, int supersample) {
    const int w = raw.width(), h = raw.height();
    std::vector<float> buf(std::size_t(w) * h * 4, 0.0f);
    if (stage == core::Stage::Depth) {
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
    const int k = supersample;
    if (k > 1 && w == img.width * k && h == img.height * k) {
        const bool nearest = stage == core::Stage::Depth || stage == core::Stage::Normals;
        img.rgba32f = downsample(buf, w, k, img.width, img.height, nearest);
        img.rawWidth = img.width;
        img.rawHeight = img.height;
        return;
    }
    img.rgba32f = std::move(buf);
    img.rawWidth = w;
    img.rawHeight = h;
}

}  // namespace bodhi::render
