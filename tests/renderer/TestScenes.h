#pragma once
// Small scenes written as glTF files for the tests, so every test states its own geometry.
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "renderer/Renderer.h"
#include "renderer/scene/Scene.h"

namespace bodhi::test {

struct TestMesh {
    std::vector<glm::vec3> positions;
    std::vector<std::uint32_t> indices;
    float roughness = 0.5f;
    glm::vec3 color{0.7f};
};

TestMesh uvSphere(glm::vec3 centre, float radius, int segments = 128, int rings = 64);
/// Axis-aligned quad: `normalAxis` 0/1/2 = x/y/z, at `offset` on that axis, spanning [lo, hi] on the
/// other two axes (in x,y,z order).
TestMesh quad(int normalAxis, float offset, glm::vec2 lo, glm::vec2 hi);

/// Writes the meshes (one material each) as a .gltf with embedded base64 buffers; returns the path.
std::string writeScene(const std::filesystem::path& dir, const std::string& name,
                       const std::vector<TestMesh>& meshes);

/// A renderer whose "default" scene is `meshes` (written to `dir`) and whose asset folder is `dir`
/// (no skies there: a uniform grey sky), so no test pays for loading the dragon.
render::Renderer makeRenderer(const std::filesystem::path& dir, const std::vector<TestMesh>& meshes);

/// Appends a quad from `origin` spanning `ex` and `ey`, UV (0,0)..(1,1), facing ex x ey
/// (counter-clockwise seen from that side), with its own material; optional COLOR_0 per corner.
void addQuad(scene::Scene& s, glm::vec3 origin, glm::vec3 ex, glm::vec3 ey,
             const scene::Material& mat, const std::vector<glm::vec4>& colors = {});
/// A glTF material (perceptual roughness, no Bodhi extras).
scene::Material gltfMaterial(glm::vec4 base, float metallic, float roughness);
/// Appends a w x h image whose texel (x, y) is texel(x, y); returns its index.
template <typename F>
int addImage(scene::Scene& s, int w, int h, F texel) {
    scene::Image img{w, h, {}, false};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            glm::u8vec4 c = texel(x, y);
            img.rgba8.insert(img.rgba8.end(), {c.r, c.g, c.b, c.a});
        }
    s.images.push_back(img);
    return int(s.images.size() - 1);
}
/// A renderer whose default scene is `s` (written as glTF to `dir`, loaded back), isotropic
/// texture filtering (the raster paths' anisotropic samplers differ on llvmpipe).
render::Renderer rendererFor(const std::filesystem::path& dir, const scene::Scene& s);

/// A desc looking from `eye` at `target` (near 0.05, far 60), raw float output (EXR) and a
/// 512² shadow map so llvmpipe stays quick; tests change what they study.
core::FrameDesc cameraDesc(glm::vec3 eye, glm::vec3 target, int width, int height, float fovDeg = 40.0f);

/// Standard base64 (for data: URIs in hand-made glTF files).
std::string base64(const std::vector<unsigned char>& bytes);

/// A fresh temp directory per test.
std::filesystem::path tempDir(const std::string& tag);

/// Raw float stage data (rows top-down) at pixel (x, y), channel c.
inline float rawAt(const core::StageImage& s, int x, int y, int c) {
    return s.rgba32f[(std::size_t(y) * s.rawWidth + x) * 4 + c];
}
const core::StageImage& stageOf(const core::FrameImage& f, core::Stage s);

/// World position of pixel (x, y) (rows top-down) from the depth stage's z/w and the desc's camera.
glm::vec3 worldAt(const core::FrameDesc& desc, const core::StageImage& depth, int x, int y);

}  // namespace bodhi::test
