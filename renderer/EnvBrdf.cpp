#include "renderer/EnvBrdf.h"

#include <algorithm>
#include <cmath>

#include "renderer/gpu/ShadingMath.h"
#include "renderer/scene/Environment.h"

namespace bodhi::render {

glm::vec2 envBrdf(float mu, float roughness, int samples) {
    const float m = std::max(roughness, gpu::kMinRoughness);
    mu = std::clamp(mu, 1e-4f, 1.0f);
    const glm::vec3 n(0, 0, 1), v(std::sqrt(1.0f - mu * mu), 0, mu);
    double a = 0.0, b = 0.0;
    for (int i = 0; i < samples; ++i)
        for (int j = 0; j < samples; ++j) {
            // Half vectors distributed as D(h) cos(theta_h), u1 x u2 stratified.
            const glm::vec2 u((i + 0.5f) / samples, (j + 0.5f) / samples);
            const glm::vec3 h = gpu::ggxHalfVector(u, m);
            const double ct = h.z;
            const float vh = glm::dot(v, h);
            if (vh <= 0.0f) continue;
            const glm::vec3 l = 2.0f * vh * h - v;
            if (l.z <= 0.0f) continue;
            // pdf of l: D cos(theta_h) / (4 v.h); cookTorrance already holds N.L.
            const double pdf = gpu::ggxD(float(ct), m) * ct / (4.0 * vh);
            if (!(pdf > 0.0)) continue;
            const double e1 = gpu::cookTorrance(n, v, l, m, glm::vec3(1.0f)).x / pdf;
            const double e0 = gpu::cookTorrance(n, v, l, m, glm::vec3(0.0f)).x / pdf;
            a += e1 - e0;
            b += e0;
        }
    const double count = double(samples) * samples;
    return {float(a / count), float(b / count)};
}

double specularAlbedoByQuadrature(float mu, float roughness, float f0, int steps) {
    const glm::vec3 n(0, 0, 1), v(std::sqrt(std::max(0.0f, 1.0f - mu * mu)), 0, mu);
    const int nt = steps, np = 2 * steps;
    double e = 0.0;
    for (int i = 0; i < nt; ++i)
        for (int j = 0; j < np; ++j) {
            const float ct = (i + 0.5f) / nt, st = std::sqrt(1.0f - ct * ct);
            const float ph = 2.0f * float(M_PI) * (j + 0.5f) / np;
            const glm::vec3 l(st * std::cos(ph), st * std::sin(ph), ct);
            e += gpu::cookTorrance(n, v, l, roughness, glm::vec3(f0)).x;
        }
    return e * (1.0 / nt) * (2.0 * M_PI / np);
}

EnvBrdfTable envBrdfTable() {
    EnvBrdfTable t;
    t.size = gpu::kEnvBrdfSize;
    t.texels.resize(std::size_t(t.size) * t.size);
    for (int y = 0; y < t.size; ++y)
        for (int x = 0; x < t.size; ++x)
            t.texels[std::size_t(y) * t.size + x] =
                envBrdf(float(x) / (t.size - 1), float(y) / (t.size - 1));
    return t;
}

glm::vec2 EnvBrdfTable::operator()(float mu, float roughness) const {
    const glm::vec2 uv = gpu::envBrdfUv(mu, roughness);
    return scene::bilinearClamped(texels, size, size, uv.x * size - 0.5f, uv.y * size - 0.5f);
}

}  // namespace bodhi::render
