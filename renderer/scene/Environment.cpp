#include "renderer/scene/Environment.h"

#include <ImfArray.h>
#include <ImfRgbaFile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "renderer/gpu/ShadingMath.h"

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
    return gpu::latLongUv(glm::normalize(d));
}

glm::vec3 latLongUvToDir(glm::vec2 uv) {
    float phi = (uv.x - 0.5f) * 2.0f * kPi, theta = uv.y * kPi;
    return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
}

glm::vec3 cubeFaceDir(int face, float s, float t) {
    return gpu::cubeFaceDirection(face, {s, t});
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
        // OpenEXR addresses the buffer from the window's origin (anywhere within +-INT_MAX / 2):
        // offset it in integers, as Imf::Slice::Make does, since base - origin as a pointer (or
        // origin.y * width as an int) overflows for an origin far from 0.
        const std::intptr_t origin = std::intptr_t(dw.min.x) + std::intptr_t(dw.min.y) * env.width;
        file.setFrameBuffer(reinterpret_cast<Imf::Rgba*>(
                                reinterpret_cast<std::uintptr_t>(&px[0][0]) -
                                static_cast<std::uintptr_t>(origin) * sizeof(Imf::Rgba)),
                            1, env.width);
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

IrradianceIntegrator::IrradianceIntegrator(const LatLong& env, int maxWidth) {
    const int w = maxWidth > 0 ? std::min(env.width, maxWidth) : env.width;
    const int h = std::max(1, static_cast<int>(std::lround(double(env.height) * w / env.width)));
    mWidth = w;
    // Source texel (x, y) goes to coarse texel (x * w / width, y * h / height) with its radiance x
    // solid angle; the coarse texel sits at the luminous centroid of what it holds (a sun keeps
    // its direction, and an uneven ratio of sizes leaves no lumps).
    std::vector<glm::dvec3> power(std::size_t(w) * h, glm::dvec3(0.0)), centroid(power);
    std::vector<double> sinPhi(env.width), cosPhi(env.width);
    for (int x = 0; x < env.width; ++x) {
        const double phi = ((x + 0.5) / env.width - 0.5) * 2.0 * kPi;
        sinPhi[x] = std::sin(phi);
        cosPhi[x] = std::cos(phi);
    }
    for (int y = 0; y < env.height; ++y) {
        const double dw = texelSolidAngle(env, y), theta = kPi * (y + 0.5) / env.height;
        const double st = std::sin(theta), ct = std::cos(theta);
        const std::size_t row = std::size_t(std::min(y * h / env.height, h - 1)) * w;
        for (int x = 0; x < env.width; ++x) {
            const glm::dvec3 p = glm::dvec3(env.texels[std::size_t(y) * env.width + x]) * dw;
            const std::size_t i = row + std::min(x * w / env.width, w - 1);
            power[i] += p;
            centroid[i] += (p.x + p.y + p.z) * glm::dvec3(st * sinPhi[x], ct, -st * cosPhi[x]);
        }
    }
    for (std::size_t i = 0; i < power.size(); ++i) {
        const double len = glm::length(centroid[i]);
        if (!(len > 0.0)) continue;  // black texels add nothing
        const glm::dvec3 d = centroid[i] / len;
        mDx.push_back(float(d.x));
        mDy.push_back(float(d.y));
        mDz.push_back(float(d.z));
        mR.push_back(float(power[i].x));
        mG.push_back(float(power[i].y));
        mB.push_back(float(power[i].z));
    }
    const std::size_t padded = (mDx.size() + kLanes - 1) / kLanes * kLanes;
    for (auto* v : {&mDx, &mDy, &mDz, &mR, &mG, &mB}) v->resize(padded, 0.0f);
}

std::vector<glm::vec3> IrradianceIntegrator::directionPowers(const std::vector<glm::vec3>& dirs) const {
    std::vector<glm::dvec3> sum(dirs.size(), glm::dvec3(0.0));
    if (dirs.empty()) return {};
    for (std::size_t i = 0; i < mDx.size(); ++i) {
        const glm::vec3 d(mDx[i], mDy[i], mDz[i]);
        std::size_t best = 0;
        float bestDot = -2.0f;
        for (std::size_t k = 0; k < dirs.size(); ++k)
            if (const float c = glm::dot(d, dirs[k]); c > bestDot) {
                bestDot = c;
                best = k;
            }
        sum[best] += glm::dvec3(mR[i], mG[i], mB[i]);
    }
    return std::vector<glm::vec3>(sum.begin(), sum.end());
}

std::vector<glm::vec3> sphereDirections(int n) {
    std::vector<glm::vec3> out;
    out.reserve(std::size_t(std::max(n, 0)));
    const double golden = kPi * (3.0 - std::sqrt(5.0));  // the golden angle
    for (int i = 0; i < n; ++i) {
        const double y = 1.0 - (i + 0.5) * 2.0 / n;  // equal-area bands from +Y to -Y
        const double r = std::sqrt(std::max(0.0, 1.0 - y * y)), phi = golden * i;
        out.emplace_back(float(r * std::cos(phi)), float(y), float(r * std::sin(phi)));
    }
    return out;
}

glm::vec3 IrradianceIntegrator::operator()(glm::vec3 n) const {
    // Float partial sums in kLanes lanes over blocks of texels, the blocks summed in double:
    // the compiler vectorises the lanes, and no float sum grows long enough to lose digits.
    constexpr std::size_t kBlock = 128 * kLanes;
    glm::dvec3 e(0.0);
    for (std::size_t b = 0; b < mDx.size(); b += kBlock) {
        float r[kLanes] = {}, g[kLanes] = {}, bl[kLanes] = {};
        const std::size_t end = std::min(mDx.size(), b + kBlock);
        for (std::size_t i = b; i < end; i += kLanes)
            for (std::size_t l = 0; l < kLanes; ++l) {
                const float c =
                    std::max(n.x * mDx[i + l] + n.y * mDy[i + l] + n.z * mDz[i + l], 0.0f);
                r[l] += mR[i + l] * c;
                g[l] += mG[i + l] * c;
                bl[l] += mB[i + l] * c;
            }
        for (std::size_t l = 0; l < kLanes; ++l) e += glm::dvec3(r[l], g[l], bl[l]);
    }
    return glm::vec3(e);
}

glm::vec3 bruteForceIrradiance(const LatLong& env, glm::vec3 n) {
    return IrradianceIntegrator(env)(n);
}

IrradianceMap projectIrradianceMap(const LatLong& env) {
    return projectIrradianceMap(IrradianceIntegrator(env, kIrradianceSourceWidth));
}

IrradianceMap projectIrradianceMap(const IrradianceIntegrator& integrate) {
    const int cols = gpu::kIrradianceMapColumns, rows = gpu::kIrradianceMapRows;
    IrradianceMap map;
    map.width = cols + 1;
    map.height = rows;
    map.texels.resize(std::size_t(map.width) * rows);
    for (int y = 0; y < rows; ++y) {
        glm::vec3* row = &map.texels[std::size_t(y) * map.width];
        for (int x = 0; x < cols; ++x)
            row[x] = integrate(latLongUvToDir({float(x) / cols, float(y) / (rows - 1)}));
        row[cols] = row[0];
    }
    return map;
}

glm::vec3 IrradianceMap::operator()(glm::vec3 n) const {
    const glm::vec2 uv = gpu::irradianceMapUv(n);
    return bilinearClamped(texels, width, height, uv.x * width - 0.5f, uv.y * height - 0.5f);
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
