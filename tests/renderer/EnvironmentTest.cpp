// The HDR environment: SH projection against brute force, lat-long/cube conventions, sanitising.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "codec/ImageCodec.h"
#include "renderer/scene/Environment.h"
#include "renderer/shaders/ShadingMath.h"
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

TEST(Exr, UnreadableFileNamesThePath) {
    try {
        scene::loadLatLongExr("/nonexistent/sky.exr");
        FAIL();
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/sky.exr"), std::string::npos);
    }
}
