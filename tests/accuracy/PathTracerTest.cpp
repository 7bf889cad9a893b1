// The path-traced final truth on scenes whose answer is known: furnace tests (a white Lambert
// surface in a uniform sky returns the sky; the glTF BRDF's furnace is in GltfBrdfTest.cpp), a
// peaked sky against brute-force irradiance, and the
// sky sampler's density. Tiny images and few samples: seconds on the CPU.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "accuracy/GltfBrdf.h"
#include "accuracy/PathTracer.h"
#include "renderer/gpu/ShadingMath.h"

namespace bodhi::accuracy {
namespace {

constexpr float kPi = 3.14159265358979f;

void addQuad(scene::Scene& s, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    auto base = std::uint32_t(s.vertices.size());
    glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
    for (glm::vec3 p : {a, b, c, d}) {
        scene::Vertex v{};
        v.position = p;
        v.normal = n;
        v.tangent = {1, 0, 0, 1};
        s.vertices.push_back(v);
        s.bounds.add(p);
    }
    s.indices.insert(s.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

scene::Scene withMaterial(scene::Scene s, float roughness, float f0) {
    scene::Material m;
    m.baseColor = {1, 1, 1, 1};
    m.roughness = roughness;
    m.f0 = f0;
    s.materials.push_back(m);
    s.meshes.push_back({0, std::uint32_t(s.indices.size()), 0, {}});
    return s;
}

// The ground y = 0, facing +Y, 100 units wide.
scene::Scene ground(float roughness = 0.5f, float f0 = 0.04f) {
    scene::Scene s;
    addQuad(s, {-50, 0, -50}, {-50, 0, 50}, {50, 0, 50}, {50, 0, -50});
    return withMaterial(s, roughness, f0);
}

// A narrow camera (10 degrees, 12x12) so every pixel sees nearly the same point and direction.
render::FrameSetup camera(glm::vec3 eye, glm::vec3 target, glm::vec3 up = {0, 1, 0}) {
    render::FrameSetup fs;
    auto& u = fs.uniforms;
    u.view = glm::lookAt(eye, target, up);
    u.proj = glm::perspective(glm::radians(10.0f), 1.0f, 0.1f, 100.0f);
    u.viewProj = u.proj * u.view;
    u.invViewProj = glm::inverse(u.viewProj);
    u.eyePos = glm::vec4(eye, 1);
    u.sunDir = {0, 1, 0, 0};
    u.sunRadiance = {0, 0, 0, 0};
    u.viewport = {12, 12, 1.0f / 12, 1.0f / 12};
    u.nearPlane = 0.1f;
    u.farPlane = 100.0f;
    u.exposure = 1.0f;
    u.skyIntensity = 1.0f;
    return fs;
}

PathOptions options(int spp, int bounces, bool specular) {
    PathOptions o;
    o.samplesPerPixel = spp;
    o.bounces = bounces;
    o.specular = specular;
    o.progress = false;
    return o;
}

glm::dvec3 meanRadiance(const Image& img) {
    glm::dvec3 sum(0.0);
    for (std::size_t p = 0; p < img.pixels(); ++p)
        for (int c = 0; c < 3; ++c) sum[c] += img.data[p * 3 + c];
    return sum / double(img.pixels());
}

void expectRelNear(glm::dvec3 got, glm::dvec3 want, double rel) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], rel * want[c]) << "channel " << c;
}

TEST(PathTracer, WhiteLambertGroundInAUniformSkyReturnsTheSky) {
    scene::Scene s = ground();
    RayScene rays(s);
    const glm::vec3 L(0.5f, 1.0f, 2.0f);
    scene::LatLong sky = scene::constantLatLong(L);
    PathTracer pt(s, rays, sky);
    PathImage img = pt.render(camera({0, 3, 3}, {0, 0, 0}), options(32, 1, false));
    EXPECT_EQ(img.droppedSamples, 0u);
    expectRelNear(meanRadiance(img.radiance), glm::dvec3(L), 0.01);
}

TEST(PathTracer, LambertGroundUnderAPeakedSkyMatchesBruteForceIrradiance) {
    scene::Scene s = ground();
    RayScene rays(s);
    // A dim gradient plus a small sun-like blob 3000x brighter: only importance sampling of
    // the sky keeps the noise of 32 samples small here.
    scene::LatLong sky;
    sky.width = 128;
    sky.height = 64;
    for (int y = 0; y < sky.height; ++y)
        for (int x = 0; x < sky.width; ++x) {
            glm::vec3 c(0.1f + 0.2f * y / sky.height, 0.2f, 0.3f);
            if (std::abs(x - 40) <= 1 && std::abs(y - 18) <= 1)
                c = glm::vec3(300.0f, 250.0f, 200.0f);
            sky.texels.push_back(c);
        }
    PathTracer pt(s, rays, sky);
    PathImage img = pt.render(camera({0, 3, 3}, {0, 0, 0}), options(32, 1, false));
    glm::dvec3 want = glm::dvec3(scene::bruteForceIrradiance(sky, {0, 1, 0})) / double(kPi);
    expectRelNear(meanRadiance(img.radiance), want, 0.02);
}

TEST(PathTracer, WhiteLambertGrooveReturnsTheSkyOnlyWithInterreflection) {
    // A 90-degree V groove along x: each face sees the other over a large part of its sky.
    scene::Scene g;
    addQuad(g, {-50, 0, 0}, {50, 0, 0}, {50, 5, -5}, {-50, 5, -5});
    addQuad(g, {-50, 0, 0}, {-50, 5, 5}, {50, 5, 5}, {50, 0, 0});
    scene::Scene s = withMaterial(g, 0.5f, 0.04f);
    RayScene rays(s);
    const glm::vec3 L(1.0f);
    scene::LatLong sky = scene::constantLatLong(L);
    PathTracer pt(s, rays, sky);
    render::FrameSetup fs = camera({0, 8, 0.001f}, {0, 0, 0}, {0, 0, 1});
    double direct = meanRadiance(pt.render(fs, options(16, 1, false)).radiance).y;
    double full = meanRadiance(pt.render(fs, options(16, 16, false)).radiance).y;
    EXPECT_LT(direct, 0.85);       // the groove hides part of the sky from direct lighting
    EXPECT_NEAR(full, 1.0, 0.02);  // white and lossless: every path ends in the sky
}

// A plane of one material: alpha is the GGX alpha itself (Bodhi's roughness convention).
scene::Scene plane(glm::vec3 base, float metallic, float alpha) {
    scene::Scene s;
    addQuad(s, {-50, 0, -50}, {-50, 0, 50}, {50, 0, 50}, {50, 0, -50});
    scene::Material m;
    m.baseColor = glm::vec4(base, 1.0f);
    m.metallic = metallic;
    m.roughness = alpha;
    m.f0 = 0.04f;
    s.materials.push_back(m);
    s.meshes.push_back({0, std::uint32_t(s.indices.size()), 0, {}});
    return s;
}

// `open` (plane()) under a roof of its material at y = 1, facing down, covering the view.
scene::Scene underARoof(scene::Scene open) {
    addQuad(open, {-50, 1, -50}, {50, 1, -50}, {50, 1, 50}, {-50, 1, 50});
    open.meshes.back().indexCount = std::uint32_t(open.indices.size());
    return open;
}

// The view direction of pixel (x, y)'s centre ray (rows top-down, as FrameImage's).
glm::vec3 centreRay(const render::FrameSetup& fs, int x, int y) {
    const auto& u = fs.uniforms;
    const int w = int(u.viewport.x), h = int(u.viewport.y);
    const glm::vec2 ndc((x + 0.5f) / w * 2.0f - 1.0f, (h - 1 - y + 0.5f) / h * 2.0f - 1.0f);
    const glm::vec4 a = u.invViewProj * glm::vec4(ndc, -1.0f, 1.0f);
    const glm::vec4 b = u.invViewProj * glm::vec4(ndc, 1.0f, 1.0f);
    return glm::normalize(glm::vec3(b) / b.w - glm::vec3(a) / a.w);
}

// The glTF specification's specular lobe times N.L for normal (0, 1, 0), written out here in
// its Smith-G1 form: F D G1(L) G1(V) / (4 N.L N.V) x N.L.
glm::dvec3 gltfSpecular(glm::dvec3 base, double metallic, double alpha, glm::dvec3 v,
                        glm::dvec3 l) {
    const glm::dvec3 n(0, 1, 0), h = glm::normalize(v + l);
    const double nl = glm::dot(n, l), nv = glm::dot(n, v), nh = glm::dot(n, h), vh = glm::dot(v, h),
                 a2 = alpha * alpha;
    const double d = a2 / (kPi * std::pow(nh * nh * (a2 - 1) + 1, 2));
    auto g1 = [&](double c) { return 2 * c / (c + std::sqrt(a2 + (1 - a2) * c * c)); };
    const double vis = g1(nl) * g1(nv) / (4 * nl * nv);
    const glm::dvec3 f0 = glm::mix(glm::dvec3(0.04), base, metallic);
    return (f0 + (1.0 - f0) * std::pow(1 - vh, 5)) * (d * vis * nl);
}

TEST(PathTracerTerms, SpecularTruthOfAPlaneUnderTheSunIsTheGltfSpecularLobe) {
    const glm::vec3 sunRadiance(3.0f, 2.0f, 1.0f);
    const glm::vec3 sunDir = glm::normalize(glm::vec3(0.0f, 1.0f, -1.2f));
    scene::LatLong sky = scene::constantLatLong(glm::vec3(0.0f));
    struct Case {
        glm::vec3 base;
        float metallic, alpha;
    };
    for (const Case c :
         {Case{{0.8f, 0.5f, 0.2f}, 0.0f, 0.3f}, Case{{0.9f, 0.6f, 0.3f}, 1.0f, 0.15f},
          Case{{1.0f, 1.0f, 1.0f}, 0.5f, 0.6f}}) {
        scene::Scene s = plane(c.base, c.metallic, c.alpha);
        RayScene rays(s);
        PathTracer pt(s, rays, sky);
        render::FrameSetup fs = camera({0, 2, 5}, {0, 0, 0});
        fs.uniforms.sunDir = glm::vec4(sunDir, 0);
        fs.uniforms.sunRadiance = glm::vec4(sunRadiance, 0);
        TermOptions o;
        o.skyRays = 4;
        const TermTruths t = pt.terms(fs, o);
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 12; ++x) {
                const std::size_t i = std::size_t(y) * 12 + x;
                ASSERT_TRUE(t.hit[i]);
                const glm::dvec3 want =
                    gltfSpecular(c.base, c.metallic, c.alpha, -glm::dvec3(centreRay(fs, x, y)),
                                 glm::dvec3(sunDir)) *
                    glm::dvec3(sunRadiance);
                for (int ch = 0; ch < 3; ++ch)
                    EXPECT_NEAR(t.specular.data[i * 3 + ch], want[ch], 2e-3 * want[ch] + 1e-6)
                        << "metallic " << c.metallic << " alpha " << c.alpha << " pixel " << x
                        << "," << y << " channel " << ch;
                // A black sky reflects nothing.
                EXPECT_EQ(t.reflection.data[i * 3], 0.0f);
            }
    }
}

TEST(PathTracerTerms, ReflectionTruthInAUniformSkyIsTheLobesDirectionalAlbedo) {
    const glm::vec3 L(0.5f, 1.0f, 2.0f);
    scene::LatLong sky = scene::constantLatLong(L);
    struct Case {
        glm::vec3 base;
        float metallic, alpha;
    };
    // A white metal (its lobe's albedo is the GGX single-scattering albedo, 1 for a mirror), a
    // coloured metal and a black dielectric (the Fresnel-weighted lobe alone, no diffuse).
    for (const Case c : {Case{{1, 1, 1}, 1.0f, 0.02f}, Case{{1, 1, 1}, 1.0f, 0.5f},
                         Case{{0.9f, 0.6f, 0.3f}, 1.0f, 0.25f}, Case{{0, 0, 0}, 0.0f, 0.3f}}) {
        scene::Scene s = plane(c.base, c.metallic, c.alpha);
        RayScene rays(s);
        PathTracer pt(s, rays, sky);
        const render::FrameSetup fs = camera({0, 2, 5}, {0, 0, 0});
        TermOptions o;
        o.skyRays = 256;
        const TermTruths t = pt.terms(fs, o);
        gltf::Material m;
        m.baseColor = c.base;
        m.metallic = c.metallic;
        m.alpha = c.alpha;
        glm::dvec3 got(0.0), want(0.0);
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 12; ++x) {
                const std::size_t i = std::size_t(y) * 12 + x;
                const float nv = -centreRay(fs, x, y).y;
                want += glm::dvec3(gltf::directionalAlbedo(m, nv, 128, 64) * L);
                for (int ch = 0; ch < 3; ++ch) got[ch] += t.reflection.data[i * 3 + ch];
                EXPECT_EQ(t.specular.data[i * 3], 0.0f);  // no sun
            }
        got /= 144.0, want /= 144.0;
        expectRelNear(got, want, 0.01);
        if (c.alpha < 0.05f && c.metallic == 1.0f) expectRelNear(got, glm::dvec3(L), 0.01);
    }
}

TEST(PathTracerTerms, UnderARoofTheSunAndTheSkyAreNotReflected) {
    // The plane of the test above under a roof at y = 1 (facing down) that covers the view: the
    // sun's specular is shadowed and a near-mirror reflects the roof, not the sky.
    const scene::Scene open = plane({1, 1, 1}, 1.0f, 0.05f), roofed = underARoof(open);
    scene::LatLong sky = scene::constantLatLong(glm::vec3(1.0f));
    render::FrameSetup fs = camera({0, 0.5f, 5}, {0, 0, 0});
    fs.uniforms.sunDir = glm::vec4(glm::normalize(glm::vec3(0, 1, -1.2f)), 0);
    fs.uniforms.sunRadiance = glm::vec4(2.0f);
    auto mean = [](const Image& img) { return meanRadiance(img).y; };
    TermOptions o;
    o.skyRays = 64;
    RayScene openRays(open), roofRays(roofed);
    const TermTruths a = PathTracer(open, openRays, sky).terms(fs, o);
    const TermTruths b = PathTracer(roofed, roofRays, sky).terms(fs, o);
    EXPECT_GT(mean(a.specular), 0.0);
    EXPECT_EQ(mean(b.specular), 0.0);
    EXPECT_GT(mean(a.reflection), 0.5);
    EXPECT_LT(mean(b.reflection), 0.02 * mean(a.reflection));
}

TEST(PathTracerTerms, PointLightTruthIsTheBrdfTimesTheLightsFalloffAndIsShadowed) {
    // One light 1.5 above the plane (its range 4, unit 1): the truth is the whole glTF BRDF x
    // N.L x the light's colour x its falloff at each pixel's point; a roof between them hides it.
    const scene::Scene open = plane({0.8f, 0.5f, 0.2f}, 0.0f, 0.3f), roofed = underARoof(open);
    scene::LatLong sky = scene::constantLatLong(glm::vec3(0.0f));
    render::FrameSetup fs = camera({0, 0.5f, 5}, {0, 0, 0});
    gpu::PointLight light{};
    light.positionRadius = {0.3f, 1.5f, 0.2f, 4.0f};
    light.color = {2.0f, 1.0f, 0.5f, 1.0f};
    fs.lights.push_back(light);
    TermOptions o;
    o.skyRays = 2;
    RayScene openRays(open), roofRays(roofed);
    const TermTruths a = PathTracer(open, openRays, sky).terms(fs, o);
    const TermTruths b = PathTracer(roofed, roofRays, sky).terms(fs, o);
    gltf::Material m;
    m.baseColor = {0.8f, 0.5f, 0.2f};
    m.alpha = 0.3f;
    const glm::vec3 eye(0, 0.5f, 5), lightPos(light.positionRadius);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 12; ++x) {
            const std::size_t i = std::size_t(y) * 12 + x;
            ASSERT_TRUE(a.hit[i]);
            const glm::vec3 dir = centreRay(fs, x, y);
            const glm::vec3 p = eye + dir * (-eye.y / dir.y);
            const float dist = glm::length(lightPos - p);
            const glm::vec3 want =
                dist < 4.0f ? gltf::evaluate(m, {0, 1, 0}, -dir, (lightPos - p) / dist) *
                                  glm::vec3(light.color) * gpu::pointLightFalloff(dist, 4.0f)
                            : glm::vec3(0.0f);
            for (int ch = 0; ch < 3; ++ch) {
                EXPECT_NEAR(a.pointLights.data[i * 3 + ch], want[ch], 2e-3 * want[ch] + 1e-6)
                    << x << "," << y;
                EXPECT_EQ(b.pointLights.data[i * 3 + ch], 0.0f) << x << "," << y;
            }
        }
    EXPECT_GT(meanRadiance(a.pointLights).x, 0.0);
}

TEST(PathTracer, SkySamplerDensityIntegratesToOneAndIsUnbiased) {
    scene::LatLong sky;
    sky.width = 64;
    sky.height = 32;
    for (int y = 0; y < sky.height; ++y)
        for (int x = 0; x < sky.width; ++x)
            sky.texels.push_back(glm::vec3(x == 10 && y == 5 ? 100.0f : 0.01f * (1 + x % 7)));
    SkySampler sampler(sky);
    double integral = 0.0, truth = 0.0;
    const int nt = 256, np = 512;
    for (int i = 0; i < nt; ++i)
        for (int j = 0; j < np; ++j) {
            glm::vec3 d = scene::latLongUvToDir({(j + 0.5f) / np, (i + 0.5f) / nt});
            double dw = 2.0 * kPi * kPi * std::sin(kPi * (i + 0.5) / nt) / (double(nt) * np);
            integral += sampler.pdf(d) * dw;
            truth += sampler.radiance(d).x * dw;
        }
    EXPECT_NEAR(integral, 1.0, 0.01);
    Rng rng(3);
    double est = 0.0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
        float pdf;
        glm::vec3 d = sampler.sample(rng.uniform(), rng.uniform(), pdf);
        ASSERT_GT(pdf, 0.0f);
        est += sampler.radiance(d).x / pdf;
    }
    EXPECT_NEAR(est / n, truth, 0.01 * truth);
}

TEST(PathTracer, ConvergedScoreIsExtrapolatedExactlyForANoiseThatFallsAsOneOverN) {
    // SSIM(n) = 0.9 - 0.2 / n: the gains halve at each doubling, both fits are exact.
    std::vector<std::pair<int, double>> at;
    for (int n : {16, 32, 64}) at.emplace_back(n, 0.9 - 0.2 / n);
    const ConvergedEstimate three = extrapolateConverged(at);
    EXPECT_NEAR(three.value, 0.9, 1e-12);
    EXPECT_NE(three.method.find("geometric"), std::string::npos);
    EXPECT_NEAR(extrapolateConverged({at[1], at[2]}).value, 0.9, 1e-12);
    // Slower convergence, gains shrinking by 0.6: the geometric fit recovers the limit.
    at.clear();
    for (int k = 0; k < 3; ++k) at.emplace_back(16 << k, 0.85 - 0.05 * std::pow(0.6, k));
    EXPECT_NEAR(extrapolateConverged(at).value, 0.85, 1e-12);
    // Counts that do not double fall back to a - b/n.
    EXPECT_NE(extrapolateConverged({{10, 0.8}, {30, 0.85}, {40, 0.86}}).method.find("b/n"),
              std::string::npos);
}

TEST(PathTracer, DisplayImageIsTheRenderersToneMapQuantisedToEightBits) {
    Image hdr(2, 1, 3, 0.0f);
    for (int c = 0; c < 3; ++c) hdr.data[3 + c] = 1.0f + c;
    Image d = displayImage(hdr, 0.42f);
    glm::vec3 g = gpu::toneMapGrade(glm::vec3(1, 2, 3), 0.42f);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(d.data[3 + c], gpu::linearToSrgb(g[c]), 0.5 / 255 + 1e-6);
        EXPECT_FLOAT_EQ(d.data[3 + c] * 255.0f, std::round(d.data[3 + c] * 255.0f));
    }
    EXPECT_NEAR(d.data[0], gpu::linearToSrgb(gpu::toneMapGrade(glm::vec3(0), 0.42f).x), 1e-6);
}

}  // namespace
}  // namespace bodhi::accuracy
