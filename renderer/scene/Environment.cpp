#include "renderer/scene/Environment.h"

#include <ImfArray.h>
#include <ImfRgbaFile.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bodhi::scene {
namespace {
constexpr float kPi = 3.14159265358979f;
constexpr float kHalfMax = 65504.0f;

float sanitize(float v, int& clamped) {
    if (!std::isfinite(v) || v < 0.0f || v > kHalfMax) {
        ++clamped;
        return std::isnan(v) || v < 0.0f ? 0.0f : kHalfMax;
    }
    return v;
}

// Real SH basis, bands 0..2, in the order used by shIrradiance().
std::array<float, 9> shBasis(glm::vec3 n) {
    return {0.282095f,
            0.488603f * n.y,
            0.488603f * n.z,
            0.488603f * n.x,
            1.092548f * n.x * n.y,
            1.092548f * n.y * n.z,
            0.315392f * (3.0f * n.z * n.z - 1.0f),
            1.092548f * n.x * n.z,
            0.546274f * (n.x * n.x - n.y * n.y)};
}

// Solid angle of lat-long texel row y.
float texelSolidAngle(const LatLong& e, int y) {
    float t0 = kPi * y / e.height, t1 = kPi * (y + 1) / e.height;
    return (2.0f * kPi / e.width) * (std::cos(t0) - std::cos(t1));
}
}  // namespace

glm::vec2 dirToLatLongUv(glm::vec3 d) {
    d = glm::normalize(d);
    float u = std::atan2(d.x, -d.z) / (2.0f * kPi) + 0.5f;
    float v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    return {u, v};
}

glm::vec3 latLongUvToDir(glm::vec2 uv) {
    float phi = (uv.x - 0.5f) * 2.0f * kPi, theta = uv.y * kPi;
    return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
}

glm::vec3 cubeFaceDir(int face, float s, float t) {
    float a = 2.0f * s - 1.0f, b = 2.0f * t - 1.0f;
    glm::vec3 d;
    switch (face) {
        case 0: d = {1, -b, -a}; break;
        case 1: d = {-1, -b, a}; break;
        case 2: d = {a, 1, b}; break;
        case 3: d = {a, -1, -b}; break;
        case 4: d = {a, -b, 1}; break;
        default: d = {-a, -b, -1}; break;
    }
    return glm::normalize(d);
}

glm::vec3 LatLong::sample(glm::vec3 dir) const {
    glm::vec2 uv = dirToLatLongUv(dir);
    float x = uv.x * width - 0.5f, y = std::clamp(uv.y * height - 0.5f, 0.0f, height - 1.0f);
    int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    float fx = x - x0, fy = y - y0;
    auto at = [&](int xx, int yy) {
        xx = ((xx % width) + width) % width;
        yy = std::clamp(yy, 0, height - 1);
        return texels[std::size_t(yy) * width + xx];
    };
    return glm::mix(glm::mix(at(x0, y0), at(x0 + 1, y0), fx), glm::mix(at(x0, y0 + 1), at(x0 + 1, y0 + 1), fx),
                    fy);
}

LatLong loadLatLongExr(const std::string& path) {
    LatLong env;
    try {
        Imf::RgbaInputFile file(path.c_str());
        auto dw = file.dataWindow();
        env.width = dw.max.x - dw.min.x + 1;
        env.height = dw.max.y - dw.min.y + 1;
        if (env.width < 2 || env.height < 2 || env.width > 16384 || env.height > 16384)
            throw std::runtime_error("unsupported size " + std::to_string(env.width) + "x" +
                                     std::to_string(env.height));
        Imf::Array2D<Imf::Rgba> px(env.height, env.width);
        file.setFrameBuffer(&px[0][0] - dw.min.x - dw.min.y * env.width, 1, env.width);
        file.readPixels(dw.min.y, dw.max.y);
        env.texels.resize(std::size_t(env.width) * env.height);
        for (int y = 0; y < env.height; ++y)
            for (int x = 0; x < env.width; ++x) {
                const Imf::Rgba& p = px[y][x];
                env.texels[std::size_t(y) * env.width + x] =
                    glm::vec3(sanitize(p.r, env.clampedTexels), sanitize(p.g, env.clampedTexels),
                              sanitize(p.b, env.clampedTexels));
            }
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": cannot read HDR environment: " + e.what());
    }
    return env;
}

LatLong constantLatLong(glm::vec3 radiance, int width, int height) {
    LatLong env;
    env.width = width;
    env.height = height;
    env.texels.assign(std::size_t(width) * height, radiance);
    return env;
}

std::array<glm::vec3, 9> projectIrradianceSH(const LatLong& env) {
    std::array<glm::dvec3, 9> acc{};
    for (int y = 0; y < env.height; ++y) {
        double dw = texelSolidAngle(env, y);
        for (int x = 0; x < env.width; ++x) {
            glm::vec3 d = latLongUvToDir({(x + 0.5f) / env.width, (y + 0.5f) / env.height});
            auto b = shBasis(d);
            glm::dvec3 L = glm::dvec3(env.texels[std::size_t(y) * env.width + x]) * dw;
            for (int i = 0; i < 9; ++i) acc[i] += L * static_cast<double>(b[i]);
        }
    }
    // Cosine-lobe convolution per band: A0 = pi, A1 = 2pi/3, A2 = pi/4.
    const double A[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4,
                         kPi / 4, kPi / 4, kPi / 4, kPi / 4};
    std::array<glm::vec3, 9> sh;
    for (int i = 0; i < 9; ++i) sh[i] = glm::vec3(acc[i] * A[i]);
    return sh;
}

glm::vec3 bruteForceIrradiance(const LatLong& env, glm::vec3 n) {
    glm::dvec3 e(0);
    for (int y = 0; y < env.height; ++y) {
        double dw = texelSolidAngle(env, y);
        for (int x = 0; x < env.width; ++x) {
            glm::vec3 d = latLongUvToDir({(x + 0.5f) / env.width, (y + 0.5f) / env.height});
            float c = glm::dot(n, d);
            if (c > 0) e += glm::dvec3(env.texels[std::size_t(y) * env.width + x]) * (dw * c);
        }
    }
    return glm::vec3(e);
}

CubeFaces latLongToCube(const LatLong& env, int size) {
    CubeFaces cube;
    cube.size = size;
    for (int f = 0; f < 6; ++f) {
        cube.faces[f].resize(std::size_t(size) * size);
        for (int t = 0; t < size; ++t)
            for (int s = 0; s < size; ++s) {
                glm::vec3 d = cubeFaceDir(f, (s + 0.5f) / size, (t + 0.5f) / size);
                cube.faces[f][std::size_t(t) * size + s] = glm::vec4(env.sample(d), 1.0f);
            }
    }
    return cube;
}

}  // namespace bodhi::scene
