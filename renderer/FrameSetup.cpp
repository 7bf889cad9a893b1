#include "renderer/FrameSetup.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "protocol/Knobs.h"
#include "renderer/shaders/ShadingMath.h"

// The knobs arrive validated (protocol::validate, which the renderer also runs); their ranges
// must fit the shaders' fixed arrays.
static_assert(bodhi::protocol::knobNamed("poisson_taps").range.hi <= bodhi::gpu::kMaxPoissonTaps);
static_assert(bodhi::protocol::knobNamed("ssao_samples").range.hi <= bodhi::gpu::kMaxSsaoSamples);
static_assert(bodhi::protocol::knobNamed("evsm_exponent").range.hi <= bodhi::gpu::kEvsmMaxExponent);

namespace bodhi::render {
namespace {
glm::vec3 v3(const protocol::Vec3& a) {
    return {a[0], a[1], a[2]};
}
}  // namespace

protocol::Camera framingCamera(const scene::Bounds& focus) {
    protocol::Camera cam;
    glm::vec3 c = focus.valid() ? focus.center() : glm::vec3(0);
    float r = focus.valid() ? std::max(focus.radius(), 1e-6f) : 1.0f;
    float fov = glm::radians(cam.fovDeg);
    glm::vec3 dir = glm::normalize(glm::vec3(0.62f, 0.32f, 0.72f));
    float dist = r / std::sin(fov * 0.5f) * 0.95f;
    glm::vec3 eye = c + dir * dist;
    cam.eye = {eye.x, eye.y, eye.z};
    cam.target = {c.x, c.y, c.z};
    cam.nearPlane = std::max(dist * 0.02f, 1e-7f);  // relative: 1 mm and 1 km models alike
    cam.farPlane = dist * 40.0f;
    return cam;
}

const std::array<glm::vec2, gpu::kMaxPoissonTaps>& poissonDisk() {
    static const auto disk = [] {
        std::array<glm::vec2, gpu::kMaxPoissonTaps> d{};
        std::mt19937 rng(1234);
        std::uniform_real_distribution<float> U(-1.0f, 1.0f);
        auto candidate = [&] {
            for (;;) {
                glm::vec2 p(U(rng), U(rng));
                if (glm::dot(p, p) <= 0.98f) return p;
            }
        };
        d[0] = candidate() * 0.3f;
        for (int i = 1; i < gpu::kMaxPoissonTaps; ++i) {
            glm::vec2 best{};
            float bestDist = -1;
            for (int k = 0; k < 30 * i; ++k) {  // Mitchell's best candidate
                glm::vec2 p = candidate();
                float m = 1e9f;
                for (int j = 0; j < i; ++j) m = std::min(m, glm::length(p - d[j]));
                if (m > bestDist) bestDist = m, best = p;
            }
            d[i] = best;
        }
        return d;
    }();
    return disk;
}

std::vector<glm::vec3> ssaoKernel(int samples) {
    std::mt19937 rng(4321);
    std::uniform_real_distribution<float> U(0.0f, 1.0f);
    std::vector<glm::vec3> k;
    for (int i = 0; i < samples; ++i) {
        glm::vec3 s;
        do s = glm::vec3(U(rng) * 2 - 1, U(rng) * 2 - 1, U(rng));
        while (glm::dot(s, s) > 1.0f || s.z < 0.05f);
        s = glm::normalize(s) * U(rng);
        float t = samples > 1 ? float(i) / float(samples - 1) : 1.0f;
        s *= glm::mix(0.1f, 1.0f, t * t);
        k.push_back(s);
    }
    return k;
}

std::vector<glm::vec2> ssaoNoise() {
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> U(0.0f, 6.2831853f);
    std::vector<glm::vec2> n;
    for (int i = 0; i < gpu::kNoiseSize * gpu::kNoiseSize; ++i) {
        float a = U(rng);
        n.emplace_back(std::cos(a), std::sin(a));
    }
    return n;
}

float sceneScale(const scene::Bounds& focus) {
    if (!focus.valid()) return 1.0f;
    const float r = std::max(focus.radius(), 1e-6f);
    return std::pow(10.0f, std::round(std::log10(r)));
}

FrameSetup makeFrameSetup(const protocol::FrameDesc& desc, const scene::Bounds& sceneBounds,
                          const scene::Bounds& focus, const std::array<glm::vec3, 9>& sh,
                          float shadowMapSize) {
    FrameSetup fs;
    fs.camera = desc.camera ? *desc.camera : framingCamera(focus);
    gpu::FrameUniforms& u = fs.uniforms;
    const auto& cam = fs.camera;
    glm::vec3 eye = v3(cam.eye), target = v3(cam.target), up = v3(cam.up);
    if (glm::length(glm::cross(glm::normalize(target - eye), glm::normalize(up))) < 1e-4f)
        up = std::abs(glm::normalize(target - eye).y) < 0.99f ? glm::vec3(0, 1, 0)
                                                              : glm::vec3(0, 0, 1);
    float aspect = float(desc.width) / float(desc.height);
    u.view = glm::lookAt(eye, target, up);
    u.proj = glm::perspective(glm::radians(cam.fovDeg), aspect, cam.nearPlane, cam.farPlane);
    u.viewProj = u.proj * u.view;
    u.invViewProj = glm::inverse(u.viewProj);
    u.invProj = glm::inverse(u.proj);
    u.eyePos = glm::vec4(eye, 1);
    fs.cameraLod = {eye, 0.5f * float(desc.height) / std::tan(glm::radians(cam.fovDeg) * 0.5f),
                    false};

    // The sun: an orthographic projection fitted to the scene's bounding sphere.
    glm::vec3 travel = v3(desc.light.direction);
    glm::vec3 sunDir = glm::length(travel) > 1e-6f ? -glm::normalize(travel) : glm::vec3(0, 1, 0);
    glm::vec3 c = sceneBounds.valid() ? sceneBounds.center() : glm::vec3(0);
    float R = sceneBounds.valid() ? std::max(sceneBounds.radius(), 1e-6f) : 1.0f;
    glm::vec3 lightUp = std::abs(sunDir.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    u.lightView = glm::lookAt(c + sunDir * (2.0f * R), c, lightUp);
    const float ln = 0.5f * R, lf = 3.5f * R;
    glm::mat4 lightProj = glm::ortho(-R, R, -R, R, ln, lf);
    u.lightViewProj = lightProj * u.lightView;
    fs.lightLod = {c, shadowMapSize / (2.0f * R), true};
    u.sunDir = glm::vec4(sunDir, 0);
    u.sunRadiance = glm::vec4(v3(desc.light.color) * desc.light.intensity, 0);
    for (int i = 0; i < 9; ++i) u.sh[i] = glm::vec4(sh[i], 0);

    u.viewport = {float(desc.width), float(desc.height), 1.0f / desc.width, 1.0f / desc.height};
    u.nearPlane = cam.nearPlane;
    u.farPlane = cam.farPlane;
    u.exposure = desc.exposure;
    u.skyIntensity = 1.0f;
    const auto& q = desc.quality;
    fs.lodPixels = q.lodPixels;
    u.minVariance = q.minVariance;
    u.bleedReduction = q.bleedReduction;
    u.poissonRadiusUv = q.poissonRadius / shadowMapSize;
    u.poissonTaps = float(q.poissonTaps);
    u.shadowFilter = float(int(q.shadowFilter));
    u.evsmExponent = q.evsmExponent;
    // Linear light depth spans [R, 3R] from the light's eye (the sphere's near and far side).
    u.lightNear = R;
    u.lightInvRange = 1.0f / (2.0f * R);
    u.shadowTexel = 2.0f * R / shadowMapSize;
    // ndc z = (2 dist - (f + n)) / (f - n) along the light; linear = (dist - R) / (2R).
    fs.shadowDepthMap = {0.5f * (lf - ln) * u.lightInvRange,
                         (0.5f * (lf + ln) - u.lightNear) * u.lightInvRange};
    u.ssaoRadius = q.ssaoRadius * sceneScale(focus.valid() ? focus : sceneBounds);
    u.ssaoSamples = float(q.ssaoSamples);
    u.ssaoBlurTaps = float(q.ssaoBlurTaps);
    u.ssaoStrength = 1.0f;
    u.edgeBlur = q.edgeBlur ? 1.0f : 0.0f;
    u.parallaxOn = q.parallax ? 1.0f : 0.0f;
    u.parallaxScale = q.parallaxScale;
    u.ssaoMethod = float(int(q.ssaoMethod));
    const auto& disk = poissonDisk();
    for (int i = 0; i < gpu::kMaxPoissonTaps; ++i) u.poisson[i] = glm::vec4(disk[i], 0, 0);
    // A kernel generated for n samples (each count keeps its near-origin density); the shader
    // reads only the first n, so the rest of the array stays zero.
    auto k = ssaoKernel(int(u.ssaoSamples));
    for (std::size_t i = 0; i < k.size(); ++i) u.ssaoKernel[i] = glm::vec4(k[i], 0);

    // Point lights: a ring around the sun's axis through the model (as in the original demo),
    // or a sunflower disk when there are many. Each colour is tinted by the environment: the SH
    // irradiance in the light's direction, normalised by the irradiance from straight up.
    int n = std::clamp(desc.pointLights.count, 0, protocol::kMaxPointLights);
    glm::vec3 fc = focus.valid() ? focus.center() : c;
    float fr = focus.valid() ? std::max(focus.radius(), 1e-6f) : R;
    glm::vec3 ax = glm::normalize(glm::cross(sunDir, lightUp));
    glm::vec3 ay = glm::cross(ax, sunDir);
    gpu::vec4 shArr[9];
    for (int i = 0; i < 9; ++i) shArr[i] = u.sh[i];
    glm::vec3 upE = gpu::shIrradiance(shArr, glm::vec3(0, 1, 0));
    float norm = std::max(glm::dot(upE, glm::vec3(0.2126f, 0.7152f, 0.0722f)), 1e-6f);
    for (int i = 0; i < n; ++i) {
        float a, r;
        if (n <= 16) {
            a = 6.2831853f * (i + 0.5f) / n;
            r = 1.3f * fr;
        } else {
            a = i * 2.39996323f;  // golden angle
            r = 1.3f * fr * std::sqrt((i + 0.5f) / n) * std::sqrt(n / 12.0f);
        }
        glm::vec3 p = fc + sunDir * (0.5f * fr) + (ax * std::cos(a) + ay * std::sin(a)) * r;
        glm::vec3 tint = gpu::shIrradiance(shArr, glm::normalize(p - fc)) / norm;
        gpu::PointLight L;
        L.positionRadius =
            glm::vec4(p, desc.pointLights.radius * sceneScale(focus.valid() ? focus : sceneBounds));
        L.color = glm::vec4(glm::min(tint, glm::vec3(4.0f)) * desc.pointLights.intensity, 1);
        fs.lights.push_back(L);
    }
    u.pointLightCount = n;
    u.maxLightsPerTile = gpu::kMaxLightsPerTile;
    return fs;
}

}  // namespace bodhi::render
