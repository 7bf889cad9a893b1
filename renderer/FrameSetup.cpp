#include "renderer/FrameSetup.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "core/Knobs.h"
#include "renderer/gpu/ShadingMath.h"

// The knobs arrive validated (core::validate, which the renderer also runs); their ranges
// must fit the shaders' fixed arrays.
static_assert(bodhi::core::knobNamed("poisson_taps").range.hi <= bodhi::gpu::kMaxPoissonTaps);
static_assert(bodhi::core::knobNamed("ssao_samples").range.hi <= bodhi::gpu::kMaxSsaoSamples);
static_assert(bodhi::core::knobNamed("evsm_exponent").range.hi <= bodhi::gpu::kEvsmMaxExponent);

namespace bodhi::render {
namespace {
glm::vec3 v3(const core::Vec3& a) {
    return {a[0], a[1], a[2]};
}
}  // namespace

core::Camera framingCamera(const scene::Bounds& focus) {
    core::Camera cam;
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

float pointLightUnit(float focusRadius) {
    return std::max(focusRadius, 1e-6f) / kPointLightUnitRadius;
}

float sceneScale(const scene::Bounds& focus) {
    if (!focus.valid()) return 1.0f;
    const float r = std::max(focus.radius(), 1e-6f);
    return std::pow(10.0f, std::round(std::log10(r)));
}

ShadowFootprint fitShadowToView(const glm::mat4& lightView, float sceneRadius,
                                const scene::Bounds& scene, glm::vec3 eye, glm::vec3 target,
                                glm::vec3 up, float fovDeg, float aspect, float nearPlane,
                                float farPlane, float mapSize) {
    const ShadowFootprint whole{{0.0f, 0.0f}, 2.0f * sceneRadius};
    const glm::vec3 fwd = glm::normalize(target - eye);
    const glm::vec3 right = glm::normalize(glm::cross(fwd, up));
    const glm::vec3 camUp = glm::cross(right, fwd);
    std::array<glm::vec3, 8> box;
    for (int i = 0; i < 8; ++i)
        box[i] = {i & 1 ? scene.max.x : scene.min.x, i & 2 ? scene.max.y : scene.min.y,
                  i & 4 ? scene.max.z : scene.min.z};
    // The stretch of the view that can hold scene points: its depth range within the box.
    float dNear = 1e30f, dFar = -1e30f;
    for (const auto& p : box) {
        const float d = glm::dot(p - eye, fwd);
        dNear = std::min(dNear, d);
        dFar = std::max(dFar, d);
    }
    dNear = std::max(dNear, nearPlane);
    dFar = std::min(dFar, farPlane);
    if (!(dFar > dNear)) return whole;
    // The part of the box the view can see: the box clipped by the frustum's six planes (each
    // box face clipped as a polygon, plus the frustum's corners inside the box), its vertices
    // projected to light-space xy.
    const float t = std::tan(glm::radians(fovDeg) * 0.5f);
    std::array<glm::vec4, 6> planes;  // inside: dot(xyz, p) + w >= 0
    const auto plane = [&](glm::vec3 n, glm::vec3 through) {
        n = glm::normalize(n);
        return glm::vec4(n, -glm::dot(n, through));
    };
    planes[0] = plane(fwd, eye + fwd * dNear);
    planes[1] = plane(-fwd, eye + fwd * dFar);
    planes[2] = plane(fwd * (t * aspect) + right, eye);
    planes[3] = plane(fwd * (t * aspect) - right, eye);
    planes[4] = plane(fwd * t + camUp, eye);
    planes[5] = plane(fwd * t - camUp, eye);
    glm::vec2 lo(1e30f), hi(-1e30f);
    const auto add = [&](glm::vec3 p) {
        const glm::vec2 q(lightView * glm::vec4(p, 1.0f));
        lo = glm::min(lo, q);
        hi = glm::max(hi, q);
    };
    static constexpr int kFaces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                         {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
    // A quad clipped by six planes keeps at most 4 + 6 vertices (room for rounding's duplicates):
    // fixed arrays, no allocation in the per-frame setup.
    std::array<glm::vec3, 16> poly, next;
    for (const auto& face : kFaces) {
        std::size_t n = 4, m = 0;
        for (int i = 0; i < 4; ++i) poly[std::size_t(i)] = box[face[i]];
        for (const auto& pl : planes) {
            m = 0;
            for (std::size_t i = 0; i < n; ++i) {
                const glm::vec3 a = poly[i], b = poly[(i + 1) % n];
                const float da = glm::dot(glm::vec3(pl), a) + pl.w;
                const float db = glm::dot(glm::vec3(pl), b) + pl.w;
                if (da >= 0.0f && m < next.size()) next[m++] = a;
                if ((da >= 0.0f) != (db >= 0.0f) && m < next.size())
                    next[m++] = a + (b - a) * (da / (da - db));
            }
            std::swap(poly, next);
            n = m;
            if (n == 0) break;
        }
        for (std::size_t i = 0; i < n; ++i) add(poly[i]);
    }
    const float span = glm::length(scene.max - scene.min);
    for (float d : {dNear, dFar})
        for (int i = 0; i < 4; ++i) {
            const glm::vec3 p = eye + fwd * d + right * (i & 1 ? 1.0f : -1.0f) * d * t * aspect +
                                camUp * (i & 2 ? 1.0f : -1.0f) * d * t;
            if (glm::all(glm::greaterThanEqual(p, scene.min - 1e-6f * span)) &&
                glm::all(glm::lessThanEqual(p, scene.max + 1e-6f * span)))
                add(p);
        }
    if (!(hi.x > lo.x && hi.y > lo.y)) return whole;
    // A margin of 2 % for the normal offset and the filter's reach at the edges.
    const glm::vec2 pad = 0.02f * (hi - lo) + glm::vec2(1e-6f * span);
    lo -= pad;
    hi += pad;
    // A square (texels stay square for the filter) whose side steps by quarter octaves below
    // the whole scene's, centred on a texel of its own grid: the projection stays put while the
    // view moves a little, so the map is reused and edges do not crawl.
    const float need = std::max(hi.x - lo.x, hi.y - lo.y);
    if (!(need < whole.side)) return whole;
    const float steps = std::floor(-4.0f * std::log2(need / whole.side));
    const float side = whole.side * std::exp2(-steps / 4.0f);
    const float texel = side / std::max(mapSize, 1.0f);
    glm::vec2 center = glm::round(0.5f * (lo + hi) / texel) * texel;
    // Keep the square inside the scene's own footprint where it fits.
    const float h = 0.5f * side, r = sceneRadius;
    center = glm::clamp(center, glm::vec2(-r + h), glm::vec2(r - h));
    return {center, side};
}

gpu::SkyOcclusionUniforms skyOcclusionUniforms(const core::Quality& q,
                                               const scene::Bounds& sceneBounds,
                                               const std::vector<glm::vec3>& dirs,
                                               const std::vector<glm::vec3>& powers) {
    static_assert(gpu::kMaxSkyDirections == core::kMaxSkyOcclusionDirections);
    gpu::SkyOcclusionUniforms so{};
    const int n = std::clamp(q.skyOcclusionDirections, 1, gpu::kMaxSkyDirections);
    const glm::vec3 c = sceneBounds.valid() ? sceneBounds.center() : glm::vec3(0);
    // A hair larger than the box's sphere, so no vertex lands exactly on a map's edge or depth 0.
    const float R = (sceneBounds.valid() ? std::max(sceneBounds.radius(), 1e-6f) : 1.0f) * 1.001f;
    const float texel = 2.0f * R / float(std::max(q.skyOcclusionSize, 1));
    so.centreRadius = glm::vec4(c, R);
    const bool on = q.skyOcclusion && dirs.size() == std::size_t(n) && powers.size() == dirs.size();
    so.params = glm::vec4(float(n), 1.5f * texel, 1.0f / float(std::max(q.skyOcclusionSize, 1)),
                          on ? 1.0f : 0.0f);
    // Never below 1: it divides the size.
    so.grid = glm::vec4(on ? float(std::max(q.skyOcclusionScale, 1)) : 1.0f, 0, 0, 0);
    if (!on) return so;
    for (int k = 0; k < n; ++k) {
        const glm::vec3 w = dirs[std::size_t(k)];
        const glm::vec3 a = std::abs(w.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        const glm::vec3 t = glm::normalize(glm::cross(a, w)), b = glm::cross(w, t);
        so.dir[k] = glm::vec4(w, 0);
        so.tangent[k] = glm::vec4(t, 0);
        so.bitangent[k] = glm::vec4(b, 0);
        so.power[k] = glm::vec4(powers[std::size_t(k)], 0);
    }
    return so;
}

glm::vec2 temporalJitter(std::uint64_t index, int phases) {
    const auto halton = [](std::uint64_t i, std::uint64_t base) {
        float f = 1.0f, r = 0.0f;
        for (; i > 0; i /= base) {
            f /= float(base);
            r += f * float(i % base);
        }
        return r;
    };
    const std::uint64_t i = index % std::uint64_t(std::max(phases, 1)) + 1;
    return {halton(i, 2) - 0.5f, halton(i, 3) - 0.5f};
}

FrameSetup makeFrameSetup(const core::FrameDesc& desc, const scene::Bounds& sceneBounds,
                          const scene::Bounds& focus, const std::array<glm::vec3, 9>& sh,
                          float shadowMapSize, std::optional<glm::vec2> jitter) {
    FrameSetup fs;
    fs.camera = desc.camera ? *desc.camera : framingCamera(focus);
    gpu::FrameUniforms& u = fs.uniforms;
    const auto& cam = fs.camera;
    glm::vec3 eye = v3(cam.eye), target = v3(cam.target), up = v3(cam.up);
    if (glm::length(glm::cross(glm::normalize(target - eye), glm::normalize(up))) < 1e-4f)
        up = std::abs(glm::normalize(target - eye).y) < 0.99f ? glm::vec3(0, 1, 0)
                                                              : glm::vec3(0, 0, 1);
    float aspect = float(desc.width) / float(desc.height);
    // Supersampled frames are rendered at ss x the size (the final pass filters them down);
    // temporally upscaled ones at render_scale x the size (the resolve writes the asked size).
    const int ss = std::clamp(desc.quality.supersample, 1, core::kMaxSupersample);
    const bool temporal = desc.quality.temporal == core::Temporal::Taa;
    constexpr core::Range kScale = core::knobNamed("render_scale").range;
    const float scale = temporal ? std::clamp(desc.quality.renderScale, float(kScale.lo),
                                              float(kScale.hi))
                                 : 1.0f;
    const int rw = std::max(1, int(std::lround(desc.width * ss * scale)));
    const int rh = std::max(1, int(std::lround(desc.height * ss * scale)));
    fs.outputWidth = desc.width;
    fs.outputHeight = desc.height;
    u.view = glm::lookAt(eye, target, up);
    u.proj = glm::perspective(glm::radians(cam.fovDeg), aspect, cam.nearPlane, cam.farPlane);
    fs.viewProjUnjittered = u.proj * u.view;
    // The sub-pixel jitter moves every rasterised sample by `jitter` render pixels: a shift of
    // clip x/y by 2 jitter / size, times w (the projection's third column).
    const bool accumulated = temporal && jitter.has_value();
    fs.jitter = accumulated ? *jitter : glm::vec2(0.0f);
    u.material.y = accumulated ? kAccumulatedTextureLodBias + std::log2(scale) : 0.0f;
    u.proj[2][0] += 2.0f * fs.jitter.x / float(rw);
    u.proj[2][1] += 2.0f * fs.jitter.y / float(rh);
    u.viewProj = u.proj * u.view;
    u.invViewProj = glm::inverse(u.viewProj);
    u.invProj = glm::inverse(u.proj);
    u.eyePos = glm::vec4(eye, 1);
    fs.cameraLod = {eye, 0.5f * float(rh) / std::tan(glm::radians(cam.fovDeg) * 0.5f), false};

    // The sun: an orthographic projection fitted to the scene's bounding sphere.
    glm::vec3 travel = v3(desc.light.direction);
    glm::vec3 sunDir = glm::length(travel) > 1e-6f ? -glm::normalize(travel) : glm::vec3(0, 1, 0);
    glm::vec3 c = sceneBounds.valid() ? sceneBounds.center() : glm::vec3(0);
    float R = sceneBounds.valid() ? std::max(sceneBounds.radius(), 1e-6f) : 1.0f;
    glm::vec3 lightUp = std::abs(sunDir.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    u.lightView = glm::lookAt(c + sunDir * (2.0f * R), c, lightUp);
    // Depth always spans the whole sphere (casters between the light and a receiver may lie
    // outside the view); only the footprint follows quality.shadow_fit.
    const float ln = 0.5f * R, lf = 3.5f * R;
    const ShadowFootprint fp =
        desc.quality.shadowFit == core::ShadowFit::View && sceneBounds.valid()
            ? fitShadowToView(u.lightView, R, sceneBounds, eye, target, up, cam.fovDeg, aspect,
                              cam.nearPlane, cam.farPlane, shadowMapSize)
            : ShadowFootprint{{0.0f, 0.0f}, 2.0f * R};
    const float h = 0.5f * fp.side;
    glm::mat4 lightProj =
        glm::ortho(fp.center.x - h, fp.center.x + h, fp.center.y - h, fp.center.y + h, ln, lf);
    u.lightViewProj = lightProj * u.lightView;
    fs.lightLod = {c, shadowMapSize / fp.side, true};
    u.sunDir = glm::vec4(sunDir, 0);
    u.sunRadiance = glm::vec4(v3(desc.light.color) * desc.light.intensity, 0);
    for (int i = 0; i < 9; ++i) u.sh[i] = glm::vec4(sh[i], 0);

    u.viewport = {float(rw), float(rh), 1.0f / float(rw), 1.0f / float(rh)};
    u.supersample = float(ss);
    u.renderScale = float(rw) / float(desc.width * ss);
    u.outputSize = {float(desc.width), float(desc.height), 1.0f / float(desc.width),
                    1.0f / float(desc.height)};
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
    u.shadowTexel = fp.side / shadowMapSize;
    // ndc z = (2 dist - (f + n)) / (f - n) along the light; linear = (dist - R) / (2R).
    fs.shadowDepthMap = {0.5f * (lf - ln) * u.lightInvRange,
                         (0.5f * (lf + ln) - u.lightNear) * u.lightInvRange};
    u.ssaoRadius = q.ssaoRadius * sceneScale(focus.valid() ? focus : sceneBounds);
    u.ssaoSamples = float(q.ssaoSamples);
    u.ssaoBlurTaps = float(q.ssaoBlurTaps);
    // Temporal accumulation anti-aliases: the edge blur would only soften what it resolved.
    u.edgeBlur = q.edgeBlur && !temporal ? 1.0f : 0.0f;
    constexpr core::Range kSharpen = core::knobNamed("temporal_sharpen").range;
    u.post.x = temporal ? std::clamp(q.temporalSharpen, float(kSharpen.lo), float(kSharpen.hi))
                        : 0.0f;
    u.parallaxOn = q.parallax ? 1.0f : 0.0f;
    u.parallaxScale = q.parallaxScale;
    u.parallaxFadeOn = q.parallaxFade ? 1.0f : 0.0f;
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
    int n = std::clamp(desc.pointLights.count, 0, core::kMaxPointLights);
    glm::vec3 fc = focus.valid() ? focus.center() : c;
    float fr = focus.valid() ? std::max(focus.radius(), 1e-6f) : R;
    // Placement, range and falloff all scale with the model (continuously: a range rounded to a
    // power of ten and a ring at 1.3 radii would drift apart by up to 10x), so a model of any
    // size is lit as the default one is at the knobs' values.
    const float unit = pointLightUnit(fr);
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
        L.positionRadius = glm::vec4(p, desc.pointLights.radius * unit);
        L.color = glm::vec4(glm::min(tint, glm::vec3(4.0f)) * desc.pointLights.intensity, unit);
        fs.lights.push_back(L);
    }
    u.pointLightCount = n;
    u.maxLightsPerTile = gpu::kMaxLightsPerTile;
    return fs;
}

}  // namespace bodhi::render
