#pragma once
// A material image as the truth reads it: decoded once to linear floats (sRGB colour decoded
// before filtering, as GL's sRGB textures do), sampled bilinearly with GL_REPEAT at full
// resolution (no mip maps: the truth integrates the pixel's footprint by its samples).
#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/scene/Scene.h"

namespace bodhi::accuracy {

struct MaterialTexture {
    int width = 0, height = 0;
    std::vector<glm::vec4> texels;

    // The sRGB transfer function's inverse (IEC 61966-2-1).
    static float srgbDecode(float c) {
        return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
    }

    explicit MaterialTexture(const scene::Image& img) : width(img.width), height(img.height) {
        texels.resize(std::size_t(width) * height);
        for (std::size_t i = 0; i < texels.size(); ++i)
            for (int c = 0; c < 4; ++c) {
                float v = img.rgba8[i * 4 + c] / 255.0f;
                texels[i][c] = img.srgb && c < 3 ? srgbDecode(v) : v;
            }
    }

    glm::vec4 sample(glm::vec2 uv) const {
        float fx = uv.x * width - 0.5f, fy = uv.y * height - 0.5f;
        float x0f = std::floor(fx), y0f = std::floor(fy);
        float tx = fx - x0f, ty = fy - y0f;
        auto wrap = [](long v, int n) { return int(((v % n) + n) % n); };
        long x0 = long(x0f), y0 = long(y0f);
        auto at = [&](long x, long y) {
            return texels[std::size_t(wrap(y, height)) * width + wrap(x, width)];
        };
        return glm::mix(glm::mix(at(x0, y0), at(x0 + 1, y0), tx),
                        glm::mix(at(x0, y0 + 1), at(x0 + 1, y0 + 1), tx), ty);
    }
};

}  // namespace bodhi::accuracy
