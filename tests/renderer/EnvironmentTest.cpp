// The HDR environment: SH projection against brute force, lat-long/cube conventions, sanitising.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <limits>
#include <utility>

#include "codec/ImageCodec.h"
#include "renderer/gpu/ShadingMath.h"
#include "renderer/scene/Environment.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;

namespace {
glm::vec3 shEval(const std::array<glm::vec3, 9>& sh, glm::vec3 n) {
    gpu::vec4 s[9];
    for (int i = 0; i < 9; ++i) s[i] = glm::vec4(sh[i], 0);
    return gpu::shIrradiance(s, n);
}
}  // namespace

TEST(SphericalHarmonics, ConstantSkyGivesPiTimesRadiance) {
    auto env = scene::constantLatLong(glm::vec3(2.0f, 1.0f, 0.5f), 256, 128);
    auto sh = scene::projectIrradianceSH(env);
    for (glm::vec3 n : {glm::vec3(0, 1, 0), glm::vec3(1, 0, 0), glm::normalize(glm::vec3(1, -2, 3))}) {
        glm::vec3 e = shEval(sh, n);
        EXPECT_NEAR(e.x, 3.14159265f * 2.0f, 0.01f);
        EXPECT_NEAR(e.y, 3.14159265f * 1.0f, 0.005f);
        EXPECT_NEAR(e.z, 3.14159265f * 0.5f, 0.003f);
    }
}

TEST(SphericalHarmonics, MatchesBruteForceIrradianceOfAGradientSky) {
    // Bright above, dark below, varying around: SH9 is exact for bands <= 2 of the cosine lobe.
    scene::LatLong env = scene::constantLatLong(glm::vec3(0), 128, 64);
    for (int y = 0; y < env.height; ++y)
        for (int x = 0; x < env.width; ++x) {
            glm::vec3 d = scene::latLongUvToDir({(x + 0.5f) / env.width, (y + 0.5f) / env.height});
            env.texels[std::size_t(y) * env.width + x] = glm::vec3(1.0f + d.y, 1.0f + 0.5f * d.x, 0.2f);
        }
    auto sh = scene::projectIrradianceSH(env);
    for (glm::vec3 n : {glm::vec3(0, 1, 0), glm::vec3(0, -1, 0), glm::normalize(glm::vec3(1, 1, 0))}) {
        glm::vec3 a = shEval(sh, n), b = scene::bruteForceIrradiance(env, n);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 0.01f * std::max(b[c], 1.0f)) << c;
    }
}

namespace {
// A sky with a sharp horizon (what SH9 rings on): a blue-white dome, a dark ground and a small
// sun 30 degrees up, each a step at its edge.
scene::LatLong sharpHorizonSky() {
    scene::LatLong env = scene::constantLatLong(glm::vec3(0), 256, 128);
    const glm::vec3 sun = glm::normalize(glm::vec3(0.3f, 0.5f, -0.8f));
    for (int y = 0; y < env.height; ++y)
        for (int x = 0; x < env.width; ++x) {
            glm::vec3 d = scene::latLongUvToDir({(x + 0.5f) / env.width, (y + 0.5f) / env.height});
            glm::vec3 L = d.y > 0.0f ? glm::vec3(0.6f, 0.8f, 1.0f) * (0.7f + 0.3f * d.y)
                                     : glm::vec3(0.04f, 0.035f, 0.03f);
            if (glm::dot(d, sun) > 0.9986f) L += glm::vec3(400.0f, 380.0f, 350.0f);  // ~3 deg
            env.texels[std::size_t(y) * env.width + x] = L;
        }
    return env;
}

// Mean relative error of `approx` against brute force over every texel, weighted by E (as the
// diffuse stage's score is), at 202 normals: a spiral over the sphere and the two poles.
template <class F>
double relativeMae(const scene::LatLong& env, F approx) {
    const scene::IrradianceIntegrator exact(env);
    std::vector<glm::vec3> normals = {{0, 1, 0}, {0, -1, 0}};
    for (int i = 0; i < 200; ++i) {
        float z = 1.0f - 2.0f * (i + 0.5f) / 200, r = std::sqrt(1 - z * z), a = i * 2.39996f;
        normals.emplace_back(r * std::cos(a), z, r * std::sin(a));
    }
    double num = 0, den = 0;
    for (glm::vec3 n : normals) {
        glm::vec3 a = approx(n), b = exact(n);
        for (int c = 0; c < 3; ++c) {
            EXPECT_TRUE(std::isfinite(a[c])) << n.x << " " << n.y << " " << n.z;
            num += std::abs(double(a[c]) - b[c]);
            den += b[c];
        }
    }
    return num / den;
}
}  // namespace

TEST(IrradianceMap, IsWithinAQuarterPercentOfBruteForceOnASharpHorizonWhereSh9MissesOnePercent) {
    const scene::LatLong env = sharpHorizonSky();
    const scene::IrradianceMap map = scene::projectIrradianceMap(env);
    ASSERT_EQ(map.width, gpu::kIrradianceMapColumns + 1);
    ASSERT_EQ(map.height, gpu::kIrradianceMapRows);
    const double mapError = relativeMae(env, map);
    const auto sh = scene::projectIrradianceSH(env);
    const double shError = relativeMae(env, [&](glm::vec3 n) { return shEval(sh, n); });
    EXPECT_LT(mapError, 0.0025);
    EXPECT_GT(shError, 0.01);  // the band limit the map replaces
    RecordProperty("map_rel_mae", std::to_string(mapError));
    RecordProperty("sh9_rel_mae", std::to_string(shError));
}

TEST(IrradianceMap, BoxFilteringTheSkyKeepsItsEnergy) {
    // A constant sky integrates to pi L whatever the filter; so does the map built from it.
    const scene::LatLong env = scene::constantLatLong(glm::vec3(2.0f, 1.0f, 0.5f), 1000, 500);
    const scene::IrradianceMap map = scene::projectIrradianceMap(env);
    for (glm::vec3 n :
         {glm::vec3(0, 1, 0), glm::vec3(0, -1, 0), glm::normalize(glm::vec3(1, -2, 3))}) {
        for (int width : {0, 256, 300}) {  // every texel, a 3.9:1 and a 3.3:1 filter
            glm::vec3 e = scene::IrradianceIntegrator(env, width)(n);
            EXPECT_NEAR(e.x, 3.14159265f * 2.0f, 2e-3f) << width;
            EXPECT_NEAR(e.z, 3.14159265f * 0.5f, 5e-4f) << width;
        }
        EXPECT_NEAR(map(n).y, 3.14159265f, 1e-3f);
    }
}

TEST(LatLong, DirectionRoundTrip) {
    for (glm::vec3 d : {glm::vec3(0, 1, 0.001f), glm::vec3(1, 0, 0), glm::vec3(0, 0, -1), glm::normalize(glm::vec3(-1, 0.3f, 2))}) {
        d = glm::normalize(d);
        glm::vec3 r = scene::latLongUvToDir(scene::dirToLatLongUv(d));
        EXPECT_NEAR(glm::dot(r, d), 1.0f, 1e-5f);
    }
    // Pinned convention: the top row is +Y, the centre column looks down -Z.
    EXPECT_NEAR(scene::latLongUvToDir({0.5f, 0.0f}).y, 1.0f, 1e-6f);
    EXPECT_NEAR(scene::latLongUvToDir({0.5f, 0.5f}).z, -1.0f, 1e-6f);
}

TEST(CubeFaces, FollowTheOpenGLFaceTable) {
    // Face centres: +X,-X,+Y,-Y,+Z,-Z.
    const glm::vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int f = 0; f < 6; ++f) EXPECT_NEAR(glm::dot(scene::cubeFaceDir(f, 0.5f, 0.5f), axes[f]), 1.0f, 1e-6f);
    // Spec table 8.19: on +X, s grows towards -Z and t towards -Y.
    glm::vec3 d = scene::cubeFaceDir(0, 0.9f, 0.1f);
    EXPECT_LT(d.z, 0);
    EXPECT_GT(d.y, 0);
}

TEST(Exr, NegativeNonFiniteAndHugeTexelsAreSanitisedOnLoad) {
    auto dir = test::tempDir("exr");
    const int w = 8, h = 4;
    std::vector<float> px(w * h * 4, 1.0f);
    px[0] = -5.0f;                                      // lossy compression undershoot
    px[5] = std::numeric_limits<float>::infinity();
    px[6] = std::numeric_limits<float>::quiet_NaN();
    px[9] = 1e9f;                                       // beyond fp16
    codec::writeFile((dir / "hostile.exr").string(), codec::encodeExr(px, w, h));
    auto env = scene::loadLatLongExr((dir / "hostile.exr").string());
    EXPECT_EQ(env.clampedTexels, 4);
    for (auto t : env.texels)
        for (int c = 0; c < 3; ++c) {
            EXPECT_TRUE(std::isfinite(t[c]));
            EXPECT_GE(t[c], 0.0f);
            EXPECT_LE(t[c], 65504.0f);
        }
}

TEST(Exr, ASkyWhoseDataWindowLiesFarFromTheOriginLoads) {
    // The loader addressed its pixels as base - origin; with the window near OpenEXR's
    // +-INT_MAX / 2 that product overflowed int and the pointer (the codec's fuzzer found the
    // same in decodeExr).
    auto dir = test::tempDir("exr-far");
    const int w = 4096, h = 2, far = INT_MAX / 2 - 16;
    std::vector<float> px(std::size_t(w) * h * 4);
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<float>(i % 7);
    for (const auto& [x, y] : {std::pair(-far, far - 1), std::pair(far - w, -far)}) {
        codec::writeFile((dir / "far.exr").string(), codec::encodeExr(px, w, h, x, y));
        const auto env = scene::loadLatLongExr((dir / "far.exr").string());
        ASSERT_EQ(env.width, w);
        ASSERT_EQ(env.height, h);
        for (std::size_t i = 0; i < env.texels.size(); ++i)
            for (int c = 0; c < 3; ++c) ASSERT_EQ(env.texels[i][c], px[i * 4 + c]) << i;
    }
}

TEST(Exr, UnreadableFileNamesThePath) {
    try {
        scene::loadLatLongExr("/nonexistent/sky.exr");
        FAIL();
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/sky.exr"), std::string::npos);
    }
}

TEST(SkyDirections, SphereDirectionsAreUnitEvenlySpreadAndDeterministic) {
    for (int n : {4, 16, 64}) {
        const auto dirs = scene::sphereDirections(n);
        ASSERT_EQ(dirs.size(), std::size_t(n));
        glm::dvec3 mean(0.0);
        double worstNearest = 0.0, bestNearest = 4.0;
        for (std::size_t i = 0; i < dirs.size(); ++i) {
            EXPECT_NEAR(glm::length(dirs[i]), 1.0f, 1e-5f);
            mean += glm::dvec3(dirs[i]);
            double nearest = 4.0;
            for (std::size_t j = 0; j < dirs.size(); ++j)
                if (j != i) nearest = std::min(nearest, double(glm::length(dirs[i] - dirs[j])));
            worstNearest = std::max(worstNearest, nearest);
            bestNearest = std::min(bestNearest, nearest);
        }
        // Balanced, and no two directions much closer than the typical spacing.
        if (n >= 16) {
            EXPECT_LT(glm::length(mean / double(n)), 0.05) << n;
        }
        EXPECT_GT(bestNearest, 0.5 * worstNearest) << n;
        EXPECT_EQ(scene::sphereDirections(n), dirs);
    }
}

TEST(SkyDirections, DirectionPowersSplitTheWholeSkyAndKeepABrightSourceInItsNearestDirection) {
    // A uniform sky: every direction gets about its 4 pi / n steradians of it.
    const scene::LatLong uniform = scene::constantLatLong(glm::vec3(1.0f), 256, 128);
    const auto dirs = scene::sphereDirections(64);
    const auto powers = scene::IrradianceIntegrator(uniform, 128).directionPowers(dirs);
    ASSERT_EQ(powers.size(), dirs.size());
    double total = 0.0;
    for (const auto& p : powers) {
        total += p.x;
        EXPECT_NEAR(p.x, 4.0 * M_PI / 64.0, 0.25 * 4.0 * M_PI / 64.0);
    }
    EXPECT_NEAR(total, 4.0 * M_PI, 1e-3 * 4.0 * M_PI);
    // A small bright blob centred on one of the directions: its power all lands there.
    scene::LatLong blob = scene::constantLatLong(glm::vec3(0.0f), 256, 128);
    const glm::vec3 sun = dirs[9];
    for (int y = 0; y < blob.height; ++y)
        for (int x = 0; x < blob.width; ++x) {
            const glm::vec3 d = scene::latLongUvToDir({(x + 0.5f) / blob.width, (y + 0.5f) / blob.height});
            if (glm::dot(d, sun) > 0.999f) blob.texels[std::size_t(y) * blob.width + x] = glm::vec3(100.0f);
        }
    const auto bp = scene::IrradianceIntegrator(blob, 128).directionPowers(dirs);
    std::size_t nearest = 0;
    for (std::size_t k = 0; k < dirs.size(); ++k)
        if (glm::dot(dirs[k], sun) > glm::dot(dirs[nearest], sun)) nearest = k;
    double sum = 0.0;
    for (const auto& p : bp) sum += p.x;
    ASSERT_GT(sum, 0.0);
    EXPECT_GT(bp[nearest].x, 0.99 * sum);
}
