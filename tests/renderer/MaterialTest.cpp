// The glTF 2.0 metallic-roughness model through the deferred pipeline, on tiny scenes built here
// (scene::Scene written by saveGltf, loaded back by the renderer): each test fails if its feature
// stops reaching the image. Both raster paths where the feature lives in the geometry passes
// (alpha test, culling), since the compute path has its own coverage code.
#include <gtest/gtest.h>

#include <cmath>

#include "renderer/Renderer.h"
#include "renderer/gpu/ShadingMath.h"
#include "renderer/scene/GltfWriter.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using core::Raster;
using core::Stage;

namespace {

using test::addImage;
using test::addQuad;
using test::gltfMaterial;
using test::rendererFor;

core::FrameDesc frontView(int w, int h) {
    auto d = test::cameraDesc({0, 0, 3.0f}, {0, 0, 0}, w, h);
    d.pointLights.count = 0;
    return d;
}

glm::vec3 rgbAt(const core::StageImage& s, int x, int y) {
    return {test::rawAt(s, x, y, 0), test::rawAt(s, x, y, 1), test::rawAt(s, x, y, 2)};
}

const Raster kBothPaths[] = {Raster::Hardware, Raster::Compute};
const char* name(Raster r) {
    return r == Raster::Compute ? "compute" : "hardware";
}

}  // namespace

TEST(Material, SpecularAndReflectionOfAMetalTakeItsBaseColourAndItsDiffuseVanishes) {
    auto dir = test::tempDir("mat_metal");
    scene::Scene s;
    // Two red quads facing the camera: a dielectric on the left, a metal on the right, whose
    // metalness comes from metallicRoughnessTexture B (factor 1) to cover the texture too.
    auto dielectric = gltfMaterial({0.9f, 0.1f, 0.1f, 1}, 0.0f, 0.4f);
    auto metal = gltfMaterial({0.9f, 0.1f, 0.1f, 1}, 1.0f, 1.0f);
    metal.metallicRoughnessImage = addImage(s, 2, 2, [](int, int) {
        return glm::u8vec4(0, 160, 255, 255);  // G: roughness 0.63 x 1, B: metallic 1
    });
    addQuad(s, {-1.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, dielectric);
    addQuad(s, {0.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, metal);
    auto r = rendererFor(dir, s);
    auto d = frontView(64, 32);
    d.light.direction = {0, 0, -1};  // the sun behind the camera: a highlight on both
    d.light.color = {1, 1, 1};
    d.stages = {Stage::Diffuse, Stage::Specular, Stage::Reflection};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& diffuse = test::stageOf(f, Stage::Diffuse);
    const auto& spec = test::stageOf(f, Stage::Specular);
    const auto& refl = test::stageOf(f, Stage::Reflection);
    const int yc = 16, xl = 32 - 11, xr = 32 + 11;  // centres of the two quads
    // The dielectric's specular is white (F0 0.04 in every channel), the metal's is red.
    glm::vec3 sd = rgbAt(spec, xl, yc), sm = rgbAt(spec, xr, yc);
    ASSERT_GT(sd.g, 0.0f) << "no highlight on the dielectric";
    EXPECT_NEAR(sd.r / sd.g, 1.0f, 0.05f);
    EXPECT_GT(sm.r, 5.0f * sm.g) << "metal specular " << sm.r << " " << sm.g;
    glm::vec3 rd = rgbAt(refl, xl, yc), rm = rgbAt(refl, xr, yc);
    EXPECT_NEAR(rd.r / std::max(rd.g, 1e-6f), 1.0f, 0.05f);
    EXPECT_GT(rm.r, 5.0f * rm.g) << "metal reflection " << rm.r << " " << rm.g;
    EXPECT_GT(rm.r, 5.0f * rd.r) << "a metal reflects its F0 (0.9), a dielectric 0.04";
    // A metal has no diffuse term; the dielectric does.
    EXPECT_GT(rgbAt(diffuse, xl, yc).r, 0.05f);
    EXPECT_LT(rgbAt(diffuse, xr, yc).r, 1e-4f);
}

TEST(Material, AMaskCutsOutTheGBufferAndTheShadowOnBothRasterPaths) {
    auto dir = test::tempDir("mat_mask");
    scene::Scene s;
    // A floor, and above it a horizontal MASK quad whose texture is opaque on its left half
    // (u < 0.5) and transparent on its right half. The sun shines straight down.
    addQuad(s, {-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, gltfMaterial({0.8f, 0.8f, 0.8f, 1}, 0, 1));
    auto mask = gltfMaterial({0.2f, 0.6f, 0.2f, 1}, 0, 1);
    mask.alphaMode = scene::AlphaMode::Mask;
    mask.alphaCutoff = 0.5f;
    mask.albedoImage =
        addImage(s, 8, 8, [](int x, int) { return glm::u8vec4(255, 255, 255, x < 4 ? 255 : 0); });
    addQuad(s, {-1, 1, 1}, {2, 0, 0}, {0, 0, -2}, mask);
    auto r = rendererFor(dir, s);
    auto d = test::cameraDesc({0, 5, 2}, {0, 0, 0}, 64, 64, 60.0f);
    d.light.direction = {0.0f, -1.0f, 0.001f};
    d.quality.shadowMapSize = 256;
    d.stages = {Stage::Depth, Stage::Shadow};
    for (Raster path : kBothPaths) {
        d.quality.raster = path;
        auto f = r.render(d);
        ASSERT_TRUE(f.ok()) << f.error;
        const auto& depth = test::stageOf(f, Stage::Depth);
        const auto& shadow = test::stageOf(f, Stage::Shadow);
        // World points under the quad's left and right halves (quarter points, x = -0.5, 0.5).
        int left = -1, right = -1;
        for (int x = 0; x < 64; ++x) {
            glm::vec3 w = test::worldAt(d, depth, x, 32);
            if (left < 0 && w.x > -0.6f) left = x;
            if (right < 0 && w.x > 0.4f) right = x;
        }
        ASSERT_GE(left, 0);
        ASSERT_GE(right, 0);
        EXPECT_NEAR(test::worldAt(d, depth, left, 32).y, 1.0f, 0.05f)
            << name(path) << ": the opaque half should be drawn";
        EXPECT_NEAR(test::worldAt(d, depth, right, 32).y, 0.0f, 0.05f)
            << name(path) << ": the cut-out half should show the floor";
        // The floor seen through the cut-out is lit: the cut-out casts nothing.
        EXPECT_GT(test::rawAt(shadow, right, 32, 0), 0.8f)
            << name(path) << ": light should pass the cut-out to the floor";
    }
    // Seen from a low angle, the floor under the opaque half is visible past the quad's edge.
    auto low = test::cameraDesc({-0.5f, 0.3f, 4.0f}, {-0.5f, 0.0f, 0.0f}, 64, 48, 50.0f);
    low.light.direction = {0.0f, -1.0f, 0.001f};
    low.quality.shadowMapSize = 256;
    low.stages = {Stage::Depth, Stage::Shadow};
    for (Raster path : kBothPaths) {
        low.quality.raster = path;
        auto f = r.render(low);
        ASSERT_TRUE(f.ok()) << f.error;
        const auto& depth = test::stageOf(f, Stage::Depth);
        const auto& shadow = test::stageOf(f, Stage::Shadow);
        std::size_t underOpaque = 0, underOpaqueDark = 0, underCut = 0, underCutLit = 0;
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 64; ++x) {
                if (test::rawAt(depth, x, y, 0) >= 1.0f) continue;
                glm::vec3 w = test::worldAt(low, depth, x, y);
                if (std::abs(w.y) > 0.02f || std::abs(w.z) > 0.8f) continue;  // floor under it
                if (w.x > -0.9f && w.x < -0.1f) {
                    ++underOpaque;
                    underOpaqueDark += test::rawAt(shadow, x, y, 0) < 0.3f;
                } else if (w.x > 0.1f && w.x < 0.9f) {
                    ++underCut;
                    underCutLit += test::rawAt(shadow, x, y, 0) > 0.8f;
                }
            }
        ASSERT_GT(underOpaque, 10u) << name(path);
        ASSERT_GT(underCut, 10u) << name(path);
        EXPECT_GT(underOpaqueDark, underOpaque * 9 / 10) << name(path) << ": opaque half casts";
        EXPECT_GT(underCutLit, underCut * 9 / 10) << name(path) << ": cut-out half casts nothing";
    }
}

TEST(Material, ASingleSidedQuadIsCulledFromBehindAndADoubleSidedOneIsNot) {
    auto dir = test::tempDir("mat_sided");
    scene::Scene s;
    auto single = gltfMaterial({0.7f, 0.7f, 0.7f, 1}, 0, 1);
    single.doubleSided = false;
    auto both = single;
    both.doubleSided = true;
    // Both face +z; the camera looks from -z at their backs.
    addQuad(s, {-1.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, single);
    addQuad(s, {0.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, both);
    auto r = rendererFor(dir, s);
    auto d = test::cameraDesc({0, 0, -3.0f}, {0, 0, 0}, 64, 32);
    d.stages = {Stage::Depth, Stage::Normals};
    for (Raster path : kBothPaths) {
        d.quality.raster = path;
        auto f = r.render(d);
        ASSERT_TRUE(f.ok()) << f.error;
        const auto& depth = test::stageOf(f, Stage::Depth);
        const auto& n = test::stageOf(f, Stage::Normals);
        // Seen from -z, the single-sided quad (x < 0) is on the image's right.
        EXPECT_GE(test::rawAt(depth, 32 + 11, 16, 0), 1.0f) << name(path) << ": back face drawn";
        ASSERT_LT(test::rawAt(depth, 32 - 11, 16, 0), 1.0f) << name(path);
        EXPECT_LT(test::rawAt(n, 32 - 11, 16, 2), -0.9f)
            << name(path) << ": a double-sided back face shades with the flipped normal";
    }
}

TEST(Material, EmissionRaisesTheFrameWhereNothingLightsItAndOcclusionDarkensOnlyAmbient) {
    auto dir = test::tempDir("mat_emissive");
    scene::Scene s;
    // Three black-ish quads: plain, emissive (factor x texture), and one whose occlusion texture
    // is 0 (strength 1) on a white base.
    auto plain = gltfMaterial({0.0f, 0.0f, 0.0f, 1}, 0, 1);
    auto glow = plain;
    glow.emissive = {1.0f, 0.5f, 0.25f};
    glow.emissiveImage =
        addImage(s, 2, 2, [](int, int) { return glm::u8vec4(255, 255, 255, 255); });
    auto white = gltfMaterial({0.8f, 0.8f, 0.8f, 1}, 0, 1);
    auto occluded = white;
    occluded.occlusionImage = addImage(s, 2, 2, [](int, int) { return glm::u8vec4(0, 0, 0, 255); });
    addQuad(s, {-1.6f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, plain);
    addQuad(s, {-0.5f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, glow);
    addQuad(s, {0.6f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, occluded);
    addQuad(s, {0.6f, -1.6f, 0}, {1, 0, 0}, {0, 1, 0}, white);
    auto r = rendererFor(dir, s);
    auto d = test::cameraDesc({0, -0.55f, 4.0f}, {0, -0.55f, 0}, 96, 64);
    d.pointLights.count = 0;
    d.light.intensity = 0.0f;  // no sun: the sky's ambient light alone
    d.stages = {Stage::Composite, Stage::Final};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& comp = test::stageOf(f, Stage::Composite);
    // Pixel columns of the quad centres at the upper row (y = 0 in world: row ~ 18).
    auto colOf = [&](float wx) {
        for (int x = 0; x < 96; ++x) {
            float ndcX = (x + 0.5f) / 96 * 2 - 1;
            float tanHalf = std::tan(glm::radians(20.0f)) * 96.0f / 64.0f;
            if (ndcX * tanHalf * 4.0f >= wx) return x;
        }
        return 95;
    };
    const int row = 18;
    glm::vec3 cPlain = rgbAt(comp, colOf(-1.1f), row), cGlow = rgbAt(comp, colOf(0.0f), row);
    EXPECT_NEAR(cGlow.r - cPlain.r, 1.0f, 0.05f) << "emitted radiance adds to the composite";
    EXPECT_NEAR(cGlow.g - cPlain.g, 0.5f, 0.05f);
    EXPECT_NEAR(cGlow.b - cPlain.b, 0.25f, 0.05f);
    // Final (graded): the occluded quad (upper right) is darker than the white one below it,
    // which has the same base colour and the same sky light.
    const auto& fin = test::stageOf(f, Stage::Final);
    const int x = colOf(1.1f);
    const float occ = test::rawAt(fin, x, row, 1), open = test::rawAt(fin, x, 64 - row, 1);
    EXPECT_LT(occ, 0.5f * open) << "occlusion 0 should remove the ambient light";
}

TEST(Material, VertexColourAndTextureTransformReachTheAlbedo) {
    auto dir = test::tempDir("mat_color_uv");
    scene::Scene s;
    // Left quad: white base, COLOR_0 blue. Right quad: a red|green texture (u < 0.5 red)
    // shifted by KHR_texture_transform offset 0.5: its left half shows green.
    auto tinted = gltfMaterial({1, 1, 1, 1}, 0, 1);
    const glm::vec4 blue(0.1f, 0.2f, 0.9f, 1.0f);
    addQuad(s, {-1.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, tinted, {blue, blue, blue, blue});
    auto shifted = gltfMaterial({1, 1, 1, 1}, 0, 1);
    shifted.albedoImage = addImage(s, 8, 2, [](int x, int) {
        return x < 4 ? glm::u8vec4(255, 0, 0, 255) : glm::u8vec4(0, 255, 0, 255);
    });
    shifted.albedoUv.offset = {0.5f, 0.0f};
    addQuad(s, {0.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, shifted);
    auto r = rendererFor(dir, s);
    auto d = frontView(64, 32);
    d.stages = {Stage::Diffuse};
    for (Raster path : kBothPaths) {
        d.quality.raster = path;
        auto f = r.render(d);
        ASSERT_TRUE(f.ok()) << f.error;
        const auto& diffuse = test::stageOf(f, Stage::Diffuse);
        glm::vec3 c = rgbAt(diffuse, 32 - 11, 16);
        EXPECT_GT(c.b, 3.0f * c.r) << name(path) << ": COLOR_0 should tint the albedo";
        glm::vec3 l = rgbAt(diffuse, 32 + 5, 16), rr = rgbAt(diffuse, 32 + 13, 16);
        EXPECT_GT(l.g, 5.0f * l.r) << name(path) << ": offset 0.5 should show green on the left";
        EXPECT_GT(rr.r, 5.0f * rr.g) << name(path) << ": and red on the right";
    }
}

TEST(Material, SamplerWrapModesAndFiltersReachTheAlbedo) {
    auto dir = test::tempDir("mat_sampler");
    scene::Scene s;
    // Three quads side by side, each reading a red|green texture over u in [0, 2] (transform
    // scale 2): past u = 1, REPEAT shows red then green, CLAMP_TO_EDGE green throughout,
    // MIRRORED_REPEAT green then red.
    const int image = addImage(s, 8, 2, [](int x, int) {
        return x < 4 ? glm::u8vec4(255, 0, 0, 255) : glm::u8vec4(0, 255, 0, 255);
    });
    using W = scene::Sampler::Wrap;
    const W wraps[] = {W::Repeat, W::ClampToEdge, W::MirroredRepeat};
    const float x0[] = {-3.0f, -0.9f, 1.2f}, width = 1.8f;
    for (int i = 0; i < 3; ++i) {
        auto m = gltfMaterial({1, 1, 1, 1}, 0, 1);
        m.albedoImage = image;
        m.albedoUv.scale = {2.0f, 1.0f};
        m.albedoSampler.wrapS = wraps[i];
        m.albedoSampler.mag = scene::Sampler::Filter::Nearest;
        m.albedoSampler.mipmaps = false;
        addQuad(s, {x0[i], -0.5f, 0}, {width, 0, 0}, {0, 1, 0}, m);
    }
    auto r = rendererFor(dir, s);  // writes dir/scene.gltf
    const scene::Scene loaded = scene::loadGltf((dir / "scene.gltf").string());
    ASSERT_GE(loaded.materials.size(), 3u);
    EXPECT_EQ(loaded.materials[1].albedoSampler.wrapS, W::ClampToEdge);
    EXPECT_EQ(loaded.materials[2].albedoSampler.wrapS, W::MirroredRepeat);
    EXPECT_EQ(loaded.materials[0].albedoSampler.mag, scene::Sampler::Filter::Nearest);
    EXPECT_FALSE(loaded.materials[0].albedoSampler.mipmaps);
    auto d = frontView(96, 32);
    d.stages = {Stage::Diffuse};
    // Half the view's width at the quads' depth is 3 tan(20 deg) x aspect 3.
    const float pxPerUnit = 48.0f / (3.0f * std::tan(glm::radians(20.0f)) * 3.0f);
    auto column = [&](int quad, float along) {
        return int(std::lround(48.0f + (x0[quad] + along * width) * pxPerUnit));
    };
    for (Raster path : kBothPaths) {
        d.quality.raster = path;
        auto f = r.render(d);
        ASSERT_TRUE(f.ok()) << f.error;
        const auto& diffuse = test::stageOf(f, Stage::Diffuse);
        auto red = [&](int quad, float along) {
            const glm::vec3 c = rgbAt(diffuse, column(quad, along), 16);
            return c.r > 5.0f * c.g ? 1 : c.g > 5.0f * c.r ? 0 : -1;
        };
        // u = 2 x along: 1.25 and 1.75 lie past the texture's edge.
        EXPECT_EQ(red(0, 0.1f), 1) << name(path) << ": inside [0, 1] all three agree";
        EXPECT_EQ(red(1, 0.1f), 1) << name(path);
        EXPECT_EQ(red(2, 0.1f), 1) << name(path);
        EXPECT_EQ(red(0, 0.625f), 1) << name(path) << ": REPEAT";
        EXPECT_EQ(red(0, 0.875f), 0) << name(path) << ": REPEAT";
        EXPECT_EQ(red(1, 0.625f), 0) << name(path) << ": CLAMP_TO_EDGE";
        EXPECT_EQ(red(1, 0.875f), 0) << name(path) << ": CLAMP_TO_EDGE";
        EXPECT_EQ(red(2, 0.625f), 0) << name(path) << ": MIRRORED_REPEAT";
        EXPECT_EQ(red(2, 0.875f), 1) << name(path) << ": MIRRORED_REPEAT";
    }
}

TEST(Material, NormalTextureScaleZeroGivesTheGeometricNormal) {
    auto dir = test::tempDir("mat_nscale");
    scene::Scene s;
    auto tilted = gltfMaterial({0.7f, 0.7f, 0.7f, 1}, 0, 1);
    tilted.normalImage =
        addImage(s, 2, 2, [](int, int) { return glm::u8vec4(220, 128, 180, 255); });
    auto flat = tilted;
    flat.normalScale = 0.0f;
    addQuad(s, {-1.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, tilted);
    addQuad(s, {0.1f, -0.5f, 0}, {1, 0, 0}, {0, 1, 0}, flat);
    auto r = rendererFor(dir, s);
    auto d = frontView(64, 32);
    d.stages = {Stage::Normals};
    auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    const auto& n = test::stageOf(f, Stage::Normals);
    EXPECT_GT(test::rawAt(n, 32 - 11, 16, 0), 0.3f) << "the normal map tilts towards +x";
    EXPECT_NEAR(test::rawAt(n, 32 + 11, 16, 0), 0.0f, 0.01f) << "scale 0: no tilt";
    EXPECT_NEAR(test::rawAt(n, 32 + 11, 16, 2), 1.0f, 0.01f);
}

namespace {
// The point lights' share of the composite (with them less without) of `scene`, framed by the
// default camera, which follows the model.
double pointLightShare(render::Renderer& r, const std::string& scene) {
    core::FrameDesc d;
    d.scene = scene;
    d.width = 48;
    d.height = 48;
    d.format = core::ImageFormat::Exr;
    d.stages = {Stage::Composite};
    d.quality.shadowMapSize = 512;
    d.pointLights.count = 12;
    auto sum = [](const core::FrameImage& f) {
        const auto& s = test::stageOf(f, Stage::Composite);
        double total = 0.0;
        for (int y = 0; y < s.height; ++y)
            for (int x = 0; x < s.width; ++x) total += gpu::luminance(rgbAt(s, x, y));
        return total / (s.width * s.height);
    };
    const auto lit = r.render(d);
    EXPECT_TRUE(lit.ok()) << lit.error;
    d.pointLights.count = 0;
    const auto unlit = r.render(d);
    EXPECT_TRUE(unlit.ok()) << unlit.error;
    return lit.ok() && unlit.ok() ? sum(lit) - sum(unlit) : 0.0;
}
}  // namespace

TEST(PointLights, AModelOfAnySizeIsLitByThemAsAtUnitSize) {
    // One sphere at several scales, one renderer: lights placed and fading at unit-scale
    // distances give a small model stepped bright patches (at 0.3) or blow it out to white
    // (at 0.05); lights that follow the model's size light every scale alike.
    auto dir = test::tempDir("point_light_scale");
    auto r = test::makeRenderer(dir, {test::uvSphere({0, 0, 0}, 1.0f, 32, 16)});
    const float scales[] = {0.3f, 0.05f, 20.0f};
    for (float scale : scales) {
        const std::string name = "s" + std::to_string(int(scale * 100));
        r.registerScene(name,
                        test::writeScene(dir, name, {test::uvSphere({0, 0, 0}, scale, 32, 16)}));
    }
    const double unit = pointLightShare(r, "default");
    ASSERT_GT(unit, 0.01) << "the lights should reach the unit sphere";
    for (float scale : scales) {
        const double share = pointLightShare(r, "s" + std::to_string(int(scale * 100)));
        EXPECT_NEAR(share / unit, 1.0, 0.1) << "scale " << scale << ": " << share << " vs " << unit;
    }
}
