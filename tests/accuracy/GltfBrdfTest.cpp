// The truth's BRDF (glTF 2.0 metallic-roughness, accuracy/GltfBrdf.h) against answers that do not
// come from its own code path: the GGX distribution's normalisation, the specification's closed
// form of V against Smith's G1 = 1 / (1 + Lambda), Heitz's weak white furnace, and the path
// tracer's importance-sampled furnace against the quadrature of the analytic BRDF.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "accuracy/GltfBrdf.h"
#include "accuracy/PathTracer.h"
#include "renderer/gpu/ShadingMath.h"

namespace bodhi::accuracy {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(GltfBrdf, GgxDistributionProjectsToOneOverTheHemisphere) {
    // integral of D(h) cos(theta_h) d omega_h = 1 for every alpha (midpoint rule in theta).
    for (float alpha : {0.02f, 0.1f, 0.3f, 0.7f, 1.0f}) {
        const int n = 200000;
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
            const double th = 0.5 * kPi * (i + 0.5) / n;
            sum += gltf::distribution(float(std::cos(th)), alpha) * std::cos(th) * std::sin(th);
        }
        EXPECT_NEAR(sum * 2.0 * kPi * 0.5 * kPi / n, 1.0, 2e-3) << "alpha " << alpha;
    }
}

TEST(GltfBrdf, VisibilityIsTheSeparableSmithG1OfEachDirectionOverFourCosines) {
    for (float alpha : {0.05f, 0.3f, 1.0f})
        for (float nl : {0.05f, 0.4f, 0.9f})
            for (float nv : {0.1f, 0.7f, 1.0f}) {
                const double g1l = 1.0 / (1.0 + gltf::smithLambda(nl, alpha));
                const double g1v = 1.0 / (1.0 + gltf::smithLambda(nv, alpha));
                EXPECT_NEAR(gltf::visibility(nl, nv, alpha) * 4.0 * nl * nv, g1l * g1v,
                            1e-5 * g1l * g1v + 1e-7)
                    << alpha << " " << nl << " " << nv;
            }
}

TEST(GltfBrdf, WeakWhiteFurnaceOfGgxAndItsSmithMaskingIsOne) {
    // Heitz 2014, eq. 18: integral of G1(v) D(h) max(0, v.h) / (n.v) d omega_h = 1.
    for (float alpha : {0.1f, 0.4f, 1.0f})
        for (double thetaV : {0.0, 0.6, 1.2}) {
            const glm::dvec3 v(std::sin(thetaV), 0.0, std::cos(thetaV));
            const int nt = 4000, np = 256;
            double sum = 0.0;
            for (int i = 0; i < nt; ++i) {
                const double th = 0.5 * kPi * (i + 0.5) / nt;
                for (int j = 0; j < np; ++j) {
                    const double ph = 2.0 * kPi * (j + 0.5) / np;
                    const glm::dvec3 h(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                                       std::cos(th));
                    sum += gltf::distribution(float(h.z), alpha) * std::max(0.0, glm::dot(v, h)) *
                           std::sin(th);
                }
            }
            sum *= (0.5 * kPi / nt) * (2.0 * kPi / np);
            const double g1 = 1.0 / (1.0 + gltf::smithLambda(float(v.z), alpha));
            EXPECT_NEAR(g1 * sum / v.z, 1.0, 3e-3) << "alpha " << alpha << " theta " << thetaV;
        }
}

TEST(GltfBrdf, WhiteMetalMirrorReflectsAllOfAUniformSky) {
    gltf::Material m;
    m.metallic = 1.0f;
    m.alpha = 0.002f;
    for (float nv : {0.3f, 0.7f, 1.0f})
        EXPECT_NEAR(gltf::directionalAlbedo(m, nv).x, 1.0, 0.01) << "N.V " << nv;
}

// The ground y = 0 facing +Y under a uniform sky, seen at 45 degrees through a narrow camera:
// every pixel returns the material's directional albedo at N.V = cos 45 times the sky.
struct Furnace {
    scene::Scene s;
    render::FrameSetup fs;
    Furnace(const scene::Material& m, bool wrongWinding = false, float eyeY = 3.0f) {
        const glm::vec3 p[4] = {{-50, 0, -50}, {-50, 0, 50}, {50, 0, 50}, {50, 0, -50}};
        for (glm::vec3 q : p) {
            scene::Vertex v{};
            v.position = q;
            v.normal = {0, 1, 0};
            v.tangent = {1, 0, 0, 1};
            s.vertices.push_back(v);
            s.bounds.add(q);
        }
        // Counter-clockwise seen from +Y is 0 1 2; the wrong winding 0 2 1 puts the geometric
        // normal at -Y against the vertex normals (+Y).
        if (wrongWinding)
            s.indices = {0, 2, 1, 0, 3, 2};
        else
            s.indices = {0, 1, 2, 0, 2, 3};
        s.materials.push_back(m);
        s.meshes.push_back({0, 6, 0, {}});
        auto& u = fs.uniforms;
        const glm::vec3 eye(0, eyeY, std::abs(eyeY));
        u.view = glm::lookAt(eye, glm::vec3(0), glm::vec3(0, 1, 0));
        u.proj = glm::perspective(glm::radians(4.0f), 1.0f, 0.1f, 100.0f);
        u.viewProj = u.proj * u.view;
        u.invViewProj = glm::inverse(u.viewProj);
        u.eyePos = glm::vec4(eye, 1);
        u.sunDir = {0, 1, 0, 0};
        u.sunRadiance = {0, 0, 0, 0};
        u.viewport = {12, 12, 1.0f / 12, 1.0f / 12};
        u.skyIntensity = 1.0f;
    }
    glm::dvec3 mean(int spp, bool specular = true) const {
        RayScene rays(s);
        const scene::LatLong sky = scene::constantLatLong(glm::vec3(1.0f));
        PathOptions o;
        o.samplesPerPixel = spp;
        o.bounces = 1;
        o.specular = specular;
        o.progress = false;
        const PathImage img = PathTracer(s, rays, sky).render(fs, o);
        EXPECT_EQ(img.droppedSamples, 0u);
        glm::dvec3 sum(0.0);
        for (std::size_t p = 0; p < img.radiance.pixels(); ++p)
            for (int c = 0; c < 3; ++c) sum[c] += img.radiance.data[p * 3 + c];
        return sum / double(img.radiance.pixels());
    }
};

scene::Material material(glm::vec3 base, float metallic, float perceptualRoughness) {
    scene::Material m;
    m.baseColor = glm::vec4(base, 1.0f);
    m.metallic = metallic;
    m.roughness = perceptualRoughness;
    m.perceptualRoughness = true;
    m.f0 = 0.04f;
    return m;
}

// The renderer claims glTF's specular lobe (renderer/gpu/ShadingMath.h, cookTorrance); the truth
// writes the same model from the specification apart (accuracy/GltfBrdf.cpp). Evaluated at the
// same directions, dielectric and metal, from a narrow lobe to alpha 1, they agree: the frame's
// specular error is then its approximations' (the split sum, relief, sky occlusion), not another
// model. A Beckmann lobe with Cook-Torrance's geometric term differs from it by 0.05-2.6x.
TEST(GltfBrdf, TheRenderersSpecularLobeIsTheSpecificationsOne) {
    const glm::vec3 n(0, 0, 1);
    int checked = 0;
    for (float alpha : {0.05f, 0.1f, 0.3f, 0.6f, 1.0f})
        for (float metallic : {0.0f, 1.0f})
            for (float thetaV = 0.0f; thetaV <= 85.0f; thetaV += 17.0f)
                for (float thetaL = 5.0f; thetaL <= 85.0f; thetaL += 16.0f)
                    for (float phi : {0.0f, 60.0f, 180.0f}) {
                        const float tv = glm::radians(thetaV), tl = glm::radians(thetaL),
                                    ph = glm::radians(phi);
                        const glm::vec3 v(std::sin(tv), 0, std::cos(tv));
                        const glm::vec3 l(std::sin(tl) * std::cos(ph), std::sin(tl) * std::sin(ph),
                                          std::cos(tl));
                        gltf::Material m;
                        m.baseColor = glm::vec3(0.9f, 0.6f, 0.3f);
                        m.metallic = metallic;
                        m.alpha = alpha;
                        glm::vec3 diffuse, spec;
                        gltf::evaluateParts(m, n, v, l, diffuse, spec);
                        const glm::vec3 f0 = metallic > 0.0f ? m.baseColor : glm::vec3(m.dielectricF0);
                        const glm::vec3 got = gpu::cookTorrance(n, v, l, alpha, f0);
                        for (int c = 0; c < 3; ++c)
                            ASSERT_NEAR(got[c], spec[c], 2e-3 * spec[c] + 1e-6)
                                << "alpha " << alpha << " metallic " << metallic << " view "
                                << thetaV << " light " << thetaL << " phi " << phi;
                        ++checked;
                    }
    EXPECT_GT(checked, 500);
}

TEST(PathTracerBrdf, FurnaceMatchesTheQuadratureOfTheGltfBrdfForMetalAndDielectric) {
    const float nv = float(std::sqrt(0.5));
    for (float metallic : {0.0f, 1.0f})
        for (float rough : {0.1f, 0.4f, 0.7f, 1.0f}) {
            const scene::Material m = material(glm::vec3(1.0f), metallic, rough);
            gltf::Material g;
            g.metallic = metallic;
            g.alpha = rough * rough;
            const double want = gltf::directionalAlbedo(g, nv).x;
            const glm::dvec3 got = Furnace(m).mean(48);
            EXPECT_NEAR(got.y, want, 0.012 * want) << "metallic " << metallic << " rough " << rough;
            if (metallic == 1.0f && rough <= 0.1f) {
                EXPECT_NEAR(got.y, 1.0, 0.015);  // a mirror
            }
        }
}

TEST(PathTracerBrdf, MetalIsTintedByItsBaseColourAndPlasticIsNot) {
    const glm::vec3 base(0.9f, 0.5f, 0.2f);
    const float nv = float(std::sqrt(0.5));
    gltf::Material g;
    g.baseColor = base;
    g.alpha = 0.3f * 0.3f;
    for (float metallic : {0.0f, 1.0f}) {
        g.metallic = metallic;
        const glm::vec3 want = gltf::directionalAlbedo(g, nv);
        const glm::dvec3 got = Furnace(material(base, metallic, 0.3f)).mean(48);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(got[c], want[c], 0.015 * want[c] + 0.002)
                << "metallic " << metallic << " channel " << c;
    }
    // The metal's reflection is its colour (red over blue ~ base), the plastic's is white.
    const glm::dvec3 metal = Furnace(material(base, 1.0f, 0.3f)).mean(32);
    EXPECT_GT(metal.x / metal.z, 3.0);
}

TEST(PathTracerBrdf, PerceptualRoughnessIsSquaredIntoAlpha) {
    scene::Material perceptual = material(glm::vec3(1.0f), 1.0f, 0.5f);
    scene::Material slope = perceptual;
    slope.perceptualRoughness = false;  // Bodhi's own: the roughness is alpha itself
    slope.roughness = 0.25f;
    const glm::dvec3 a = Furnace(perceptual).mean(16), b = Furnace(slope).mean(16);
    EXPECT_EQ(a.y, b.y);
    slope.roughness = 0.5f;
    EXPECT_GT(std::abs(Furnace(slope).mean(16).y - a.y), 0.01);
}

TEST(PathTracerBrdf, WronglyWoundTriangleShadesByItsNormalsNotBlack) {
    // Lambert only: a white surface in a white sky returns the sky whichever way it is wound.
    const scene::Material m = material(glm::vec3(1.0f), 0.0f, 0.5f);
    EXPECT_NEAR(Furnace(m, false).mean(16, false).y, 1.0, 0.01);
    EXPECT_NEAR(Furnace(m, true).mean(16, false).y, 1.0, 0.01);
    // And with the full BRDF, the same albedo both ways.
    const double right = Furnace(m, false).mean(32).y, wrong = Furnace(m, true).mean(32).y;
    EXPECT_NEAR(wrong, right, 0.01 * right);
    // A double-sided plane seen from below shades with its normals turned to the eye.
    EXPECT_NEAR(Furnace(m, false, -3.0f).mean(16, false).y, 1.0, 0.01);
}

}  // namespace
}  // namespace bodhi::accuracy
