#include "accuracy/GltfBrdf.h"

#include <algorithm>
#include <cmath>

namespace bodhi::accuracy::gltf {
namespace {

float clampAlpha(float a) {
    return std::clamp(a, kMinAlpha, 1.0f);
}

// Tangent t and bitangent b completing unit n (Duff et al. 2017).
void basis(glm::vec3 n, glm::vec3& t, glm::vec3& b) {
    float sign = std::copysign(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float c = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
    b = {c, sign + n.y * n.y * a, -n.y};
}

float luminance(glm::vec3 c) {
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

}  // namespace

namespace {
// D with sin^2(theta_h) given apart: (N.H)^2 (a^2 - 1) + 1 = sin^2 + a^2 cos^2, where 1 - (N.H)^2
// in float loses every digit near the peak of a narrow lobe (theta_h ~ alpha ~ 1e-3).
float distributionSin2(float nh, float sin2, float alpha) {
    if (nh <= 0.0f) return 0.0f;
    const float a2 = clampAlpha(alpha) * clampAlpha(alpha);
    const float d = sin2 + a2 * nh * nh;
    return a2 / (kPi * d * d);
}
}  // namespace

float distribution(float nh, float alpha) {
    return distributionSin2(nh, std::max(0.0f, 1.0f - nh * nh), alpha);
}

float smithLambda(float cosTheta, float alpha) {
    const float c2 = std::clamp(cosTheta * cosTheta, 1e-12f, 1.0f);
    const float tan2 = (1.0f - c2) / c2;
    const float a = clampAlpha(alpha);
    return 0.5f * (-1.0f + std::sqrt(1.0f + a * a * tan2));
}

float visibility(float nl, float nv, float alpha) {
    const float a2 = clampAlpha(alpha) * clampAlpha(alpha);
    nl = std::abs(nl), nv = std::abs(nv);
    const float gl = nl + std::sqrt(a2 + (1.0f - a2) * nl * nl);
    const float gv = nv + std::sqrt(a2 + (1.0f - a2) * nv * nv);
    return 1.0f / (gl * gv);
}

float schlick(float f0, float vh) {
    const float m = 1.0f - std::min(std::abs(vh), 1.0f);
    const float m2 = m * m;
    return f0 + (1.0f - f0) * m2 * m2 * m;
}

void evaluateParts(const Material& m, glm::vec3 n, glm::vec3 v, glm::vec3 l, glm::vec3& diffuse,
                   glm::vec3& specular) {
    diffuse = specular = glm::vec3(0.0f);
    const float nl = glm::dot(n, l), nv = glm::dot(n, v);
    if (nl <= 0.0f || nv <= 0.0f) return;
    const glm::vec3 h = glm::normalize(v + l);
    const float nh = glm::dot(n, h), vh = glm::dot(v, h), lh = glm::dot(l, h);
    // chi+(H.L) and chi+(H.V) of the specification's G.
    const glm::vec3 nxh = glm::cross(n, h);
    const float microfacet =
        vh > 0.0f && lh > 0.0f
            ? visibility(nl, nv, m.alpha) * distributionSin2(nh, glm::dot(nxh, nxh), m.alpha)
            : 0.0f;
    const float metallic = std::clamp(m.metallic, 0.0f, 1.0f);
    const float fDielectric = schlick(m.dielectricF0, vh);
    // dielectric_brdf = fresnel_mix: Lambert (1 - F) + specular F.
    const glm::vec3 dielectricDiffuse = m.baseColor * ((1.0f - fDielectric) / kPi);
    const float dielectricSpecular = fDielectric * microfacet;
    // metal_brdf = conductor_fresnel: specular x (base + (1 - base) (1 - |V.H|)^5).
    glm::vec3 metal;
    for (int c = 0; c < 3; ++c) metal[c] = schlick(m.baseColor[c], vh) * microfacet;
    diffuse = dielectricDiffuse * (1.0f - metallic) * nl;
    specular = (glm::vec3(dielectricSpecular) * (1.0f - metallic) + metal * metallic) * nl;
}

glm::vec3 evaluate(const Material& m, glm::vec3 n, glm::vec3 v, glm::vec3 l) {
    glm::vec3 d, s;
    evaluateParts(m, n, v, l, d, s);
    return d + s;
}

float specularWeight(const Material& m, glm::vec3 n, glm::vec3 v) {
    const float metallic = std::clamp(m.metallic, 0.0f, 1.0f);
    const float nv = std::clamp(glm::dot(n, v), 0.0f, 1.0f);
    const float fd = schlick(m.dielectricF0, nv);
    const float spec = fd * (1.0f - metallic) + luminance(m.baseColor) * metallic + 1e-6f;
    const float diff = luminance(m.baseColor) * (1.0f - fd) * (1.0f - metallic);
    if (diff <= 0.0f) return 1.0f;
    return std::clamp(spec / (spec + diff), 0.1f, 0.9f);
}

glm::vec3 sample(const Material& m, glm::vec3 n, glm::vec3 v, float ps, float u0, float u1,
                 float u2) {
    glm::vec3 t, b;
    basis(n, t, b);
    const float phi = 2.0f * kPi * u2;
    if (u0 < ps) {
        // D(h) (N.H) is normalised over the hemisphere; its inverse CDF in cos^2(theta_h):
        // cos^2 = (1 - u) / (1 + (alpha^2 - 1) u).
        const float a2 = clampAlpha(m.alpha) * clampAlpha(m.alpha);
        const float cos2 = (1.0f - u1) / (1.0f + (a2 - 1.0f) * u1);
        const float cosT = std::sqrt(std::clamp(cos2, 0.0f, 1.0f));
        const float sinT = std::sqrt(std::max(0.0f, 1.0f - cosT * cosT));
        const glm::vec3 h = t * (sinT * std::cos(phi)) + b * (sinT * std::sin(phi)) + n * cosT;
        return 2.0f * glm::dot(v, h) * h - v;
    }
    const float r = std::sqrt(u1);
    return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
           n * std::sqrt(std::max(0.0f, 1.0f - u1));
}

float pdf(const Material& m, glm::vec3 n, glm::vec3 v, glm::vec3 l, float ps) {
    const float nl = glm::dot(n, l);
    if (nl <= 0.0f) return 0.0f;
    float p = (1.0f - ps) * nl / kPi;
    if (ps > 0.0f) {
        const glm::vec3 h = glm::normalize(v + l);
        const float nh = glm::dot(n, h), vh = glm::dot(v, h);
        const glm::vec3 nxh = glm::cross(n, h);
        if (vh > 0.0f && nh > 0.0f)
            p += ps * distributionSin2(nh, glm::dot(nxh, nxh), m.alpha) * nh / (4.0f * vh);
    }
    return p;
}

glm::vec3 directionalAlbedo(const Material& m, float nv, int thetaSteps, int phiSteps) {
    nv = std::clamp(nv, 1e-4f, 1.0f);
    const glm::vec3 n(0, 0, 1), v(std::sqrt(1.0f - nv * nv), 0.0f, nv);
    const double a = clampAlpha(m.alpha), dphi = 2.0 * kPi / phiSteps;
    glm::dvec3 sum(0.0);
    // The diffuse part is smooth: midpoint rule over (theta_l, phi_l).
    for (int i = 0; i < thetaSteps; ++i) {
        const double th = 0.5 * kPi * (i + 0.5) / thetaSteps, dth = 0.5 * kPi / thetaSteps;
        for (int j = 0; j < phiSteps; ++j) {
            const double ph = dphi * (j + 0.5);
            const glm::vec3 l(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              std::cos(th));
            glm::vec3 d, s;
            evaluateParts(m, n, v, l, d, s);
            sum += glm::dvec3(d) * (std::sin(th) * dth * dphi);
        }
    }
    // The specular part over the half vector, theta_h = atan(a tan(pi/2 s)) for s in [0, 1): the
    // grid is dense where the GGX lobe is; d theta_h / ds = a (pi/2) sec^2(pi/2 s) /
    // (1 + a^2 tan^2(pi/2 s)); d omega_l = 4 (V.H) d omega_h.
    for (int i = 0; i < thetaSteps; ++i) {
        const double s = (i + 0.5) / thetaSteps;
        const double q = 0.5 * kPi * s, tq = std::tan(q);
        const double th = std::atan(a * tq);
        const double dth =
            a * 0.5 * kPi / (std::cos(q) * std::cos(q)) / (1.0 + a * a * tq * tq) / thetaSteps;
        for (int j = 0; j < phiSteps; ++j) {
            const double ph = dphi * (j + 0.5);
            const glm::dvec3 h(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                               std::cos(th));
            const double vh = glm::dot(glm::dvec3(v), h);
            if (vh <= 0.0) continue;
            const glm::dvec3 l = 2.0 * vh * h - glm::dvec3(v);
            if (l.z <= 0.0) continue;
            glm::vec3 d, sp;
            evaluateParts(m, n, v, glm::normalize(glm::vec3(l)), d, sp);
            sum += glm::dvec3(sp) * (4.0 * vh * std::sin(th) * dth * dphi);
        }
    }
    return glm::vec3(sum);
}

}  // namespace bodhi::accuracy::gltf
