#include "codec/Yuv.h"

#include <algorithm>
#include <cmath>

namespace bodhi::codec::yuv {
namespace {

std::uint8_t clamp8(float v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

float lumaOf(float r, float g, float b) {
    return kKr * r + kKg * g + kKb * b;
}

}  // namespace

void rgbaToNv12(std::span<const std::uint8_t> rgba, const Nv12Layout& l,
                std::span<std::uint8_t> out) {
    const int w = l.width, h = l.height;
    std::uint8_t* luma = out.data();
    std::uint8_t* chroma = out.data() + l.lumaBytes();
    auto px = [&](int x, int y, int c) {
        x = std::min(x, w - 1);
        return rgba[(std::size_t(y) * w + x) * 4 + c] / 255.0f;
    };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < l.stride; ++x)
            luma[std::size_t(y) * l.stride + x] =
                clamp8(kLumaOffset + kLumaScale * lumaOf(px(x, y, 0), px(x, y, 1), px(x, y, 2)));
    for (int by = 0; by < h / 2; ++by)
        for (int bx = 0; bx < l.stride / 2; ++bx) {
            float r = 0, g = 0, b = 0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    r += px(2 * bx + dx, 2 * by + dy, 0);
                    g += px(2 * bx + dx, 2 * by + dy, 1);
                    b += px(2 * bx + dx, 2 * by + dy, 2);
                }
            r *= 0.25f, g *= 0.25f, b *= 0.25f;
            const float y = lumaOf(r, g, b);
            std::uint8_t* c = chroma + std::size_t(by) * l.stride + 2 * bx;
            c[0] = clamp8(kChromaOffset + kChromaScale * (b - y) / (2.0f * (1.0f - kKb)));
            c[1] = clamp8(kChromaOffset + kChromaScale * (r - y) / (2.0f * (1.0f - kKr)));
        }
}

void nv12ToRgba(const std::uint8_t* luma, int lumaStride, const std::uint8_t* chroma,
                int chromaStride, int width, int height, std::span<std::uint8_t> rgba) {
    const int cw = width / 2, ch = height / 2;
    // Chroma sample (i, j) sits at the centre of its 2x2 block (rgbaToNv12 averages the block), so
    // pixel x reads chroma at x / 2 - 0.25: between its own block and the nearer neighbour.
    auto weights = [](int p, int n, int& lo, int& hi, float& t) {
        const float c = 0.5f * float(p) - 0.25f;
        lo = std::clamp(int(std::floor(c)), 0, n - 1);
        hi = std::min(lo + 1, n - 1);
        t = std::clamp(c - float(lo), 0.0f, 1.0f);
    };
    for (int y = 0; y < height; ++y) {
        int y0, y1;
        float ty;
        weights(y, ch, y0, y1, ty);
        for (int x = 0; x < width; ++x) {
            int x0, x1;
            float tx;
            weights(x, cw, x0, x1, tx);
            auto at = [&](int cx, int cy, int k) {
                return float(chroma[std::size_t(cy) * chromaStride + std::size_t(cx) * 2 + k]);
            };
            auto sample = [&](int k) {
                const float top = at(x0, y0, k) + tx * (at(x1, y0, k) - at(x0, y0, k));
                const float bottom = at(x0, y1, k) + tx * (at(x1, y1, k) - at(x0, y1, k));
                return top + ty * (bottom - top);
            };
            const float yy = (luma[std::size_t(y) * lumaStride + x] - kLumaOffset) / kLumaScale;
            const float cb = (sample(0) - kChromaOffset) / kChromaScale;
            const float cr = (sample(1) - kChromaOffset) / kChromaScale;
            const float r = yy + 2.0f * (1.0f - kKr) * cr;
            const float b = yy + 2.0f * (1.0f - kKb) * cb;
            const float g = (yy - kKr * r - kKb * b) / kKg;
            std::uint8_t* o = rgba.data() + (std::size_t(y) * width + x) * 4;
            o[0] = clamp8(r * 255.0f);
            o[1] = clamp8(g * 255.0f);
            o[2] = clamp8(b * 255.0f);
            o[3] = 255;
        }
    }
}

}  // namespace bodhi::codec::yuv
