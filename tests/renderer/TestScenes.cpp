#include "tests/renderer/TestScenes.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <unistd.h>

#include <gtest/gtest.h>

#include "renderer/FrameSetup.h"
#include "renderer/scene/GltfWriter.h"

namespace bodhi::test {

TestMesh uvSphere(glm::vec3 c, float r, int seg, int rings) {
    TestMesh m;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= seg; ++i) {
            float th = 3.14159265f * j / rings, ph = 6.2831853f * i / seg;
            m.positions.push_back(c + r * glm::vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)));
        }
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < seg; ++i) {
            std::uint32_t a = j * (seg + 1) + i, b = a + seg + 1;
            m.indices.insert(m.indices.end(), {a, a + 1, b, a + 1, b + 1, b});
        }
    return m;
}

TestMesh quad(int axis, float offset, glm::vec2 lo, glm::vec2 hi) {
    TestMesh m;
    int u = (axis + 1) % 3, v = (axis + 2) % 3;
    if (u > v) std::swap(u, v);
    glm::vec2 corners[4] = {{lo.x, lo.y}, {hi.x, lo.y}, {hi.x, hi.y}, {lo.x, hi.y}};
    for (auto& c : corners) {
        glm::vec3 p(0);
        p[axis] = offset;
        p[u] = c.x;
        p[v] = c.y;
        m.positions.push_back(p);
    }
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

std::string writeScene(const std::filesystem::path& dir, const std::string& name, const std::vector<TestMesh>& meshes) {
    scene::Scene s;
    for (const auto& m : meshes) {
        scene::Material mat;
        mat.baseColor = glm::vec4(m.color, 1.0f);
        mat.roughness = m.roughness;
        scene::addMesh(s, name, m.positions, m.indices, mat);
    }
    std::string path = (dir / (name + ".gltf")).string();
    scene::saveGltf(s, path);
    return path;
}

render::Renderer makeRenderer(const std::filesystem::path& dir, const std::vector<TestMesh>& meshes) {
    render::RendererOptions o;
    o.scenePath = writeScene(dir, "scene", meshes);
    o.assetDir = dir.string();
    o.log = false;
    return render::Renderer(o);
}

// A quad from `origin` spanning `ex` and `ey`, UV (0,0)..(1,1), facing ex x ey (counter-clockwise
// seen from that side), with its own material; optional COLOR_0 for its four corners.
void addQuad(scene::Scene& s, glm::vec3 origin, glm::vec3 ex, glm::vec3 ey,
             const scene::Material& mat, const std::vector<glm::vec4>& colors) {
    const glm::vec3 n = glm::normalize(glm::cross(ex, ey));
    const auto base = std::uint32_t(s.vertices.size());
    const glm::vec2 uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const glm::vec3 p[4] = {origin, origin + ex, origin + ex + ey, origin + ey};
    for (int i = 0; i < 4; ++i) {
        s.vertices.push_back({p[i], n, uv[i], glm::vec4(glm::normalize(ex), 1.0f)});
        s.bounds.add(p[i]);
    }
    if (!colors.empty() || !s.colors.empty()) {
        s.colors.resize(base, glm::vec4(1.0f));
        for (int i = 0; i < 4; ++i) s.colors.push_back(colors.empty() ? glm::vec4(1) : colors[i]);
    }
    scene::Mesh mesh;
    mesh.firstIndex = std::uint32_t(s.indices.size());
    mesh.indexCount = 6;
    mesh.material = int(s.materials.size());
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) s.indices.push_back(base + i);
    s.meshes.push_back(mesh);
    s.materials.push_back(mat);
}

// A glTF material (perceptual roughness, no Bodhi extras).
scene::Material gltfMaterial(glm::vec4 base, float metallic, float roughness) {
    scene::Material m;
    m.baseColor = base;
    m.metallic = metallic;
    m.roughness = roughness;
    m.perceptualRoughness = true;
    return m;
}

render::Renderer rendererFor(const std::filesystem::path& dir, const scene::Scene& s) {
    const auto path = (dir / "scene.gltf").string();
    scene::saveGltf(s, path);
    render::RendererOptions o;
    o.scenePath = path;
    o.assetDir = dir.string();
    o.log = false;
    o.maxAnisotropy = 1.0f;  // the paths' samplers differ on llvmpipe with it (ComputeRasterTest)
    return render::Renderer(o);
}

core::FrameDesc cameraDesc(glm::vec3 eye, glm::vec3 target, int width, int height, float fovDeg) {
    core::FrameDesc d;
    d.width = width;
    d.height = height;
    core::Camera c;
    c.eye = {eye.x, eye.y, eye.z};
    c.target = {target.x, target.y, target.z};
    c.fovDeg = fovDeg;
    c.nearPlane = 0.05f;
    c.farPlane = 60.0f;
    d.camera = c;
    d.format = core::ImageFormat::Exr;
    d.quality.shadowMapSize = 512;
    return d;
}

std::string base64(const std::vector<unsigned char>& in) {
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        unsigned v = in[i] << 16 | in[i + 1] << 8 | in[i + 2];
        for (int k = 3; k >= 0; --k) out += t[(v >> (6 * k)) & 63];
    }
    if (i < in.size()) {
        unsigned v = in[i] << 16 | (i + 1 < in.size() ? in[i + 1] << 8 : 0);
        out += t[(v >> 18) & 63];
        out += t[(v >> 12) & 63];
        out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

std::filesystem::path tempDir(const std::string& tag) {
    static std::atomic<int> n{0};
    auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = tag + "_" + (info ? std::string(info->name()) : "x") + "_" + std::to_string(::getpid()) + "_" +
                       std::to_string(n++);
    auto p = std::filesystem::temp_directory_path() / "bodhi-tests" / name;
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
}

const core::StageImage& stageOf(const core::FrameImage& f, core::Stage s) {
    for (const auto& i : f.stages)
        if (i.stage == s) return i;
    throw std::runtime_error("stage not in frame");
}

glm::vec3 worldAt(const core::FrameDesc& desc, const core::StageImage& depth, int x, int y) {
    scene::Bounds b;
    b.add(glm::vec3(-1));
    b.add(glm::vec3(1));
    auto setup = render::makeFrameSetup(desc, b, b, {}, 1024.0f);
    float d = rawAt(depth, x, y, 0);
    int glRow = depth.rawHeight - 1 - y;
    glm::vec4 ndc((x + 0.5f) / depth.rawWidth * 2 - 1, (glRow + 0.5f) / depth.rawHeight * 2 - 1, d * 2 - 1, 1);
    glm::vec4 w = setup.uniforms.invViewProj * ndc;
    return glm::vec3(w) / w.w;
}

}  // namespace bodhi::test
