// Each malformed-asset path gives a clear error naming the file and the problem (never a crash or
// an Inf in a vertex buffer); repairable input (bad normals, no tangents) is repaired.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "renderer/scene/GltfWriter.h"
#include "renderer/scene/Scene.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using nlohmann::json;

namespace {

// One triangle: positions (3 x vec3), normals (3 x vec3), indices (3 x u16), in one buffer.
struct Tri {
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    float nrm[9] = {0, 0, 1, 0, 0, 1, 0, 0, 1};
    uint16_t idx[3] = {0, 1, 2};
    std::vector<unsigned char> bytes() const {
        std::vector<unsigned char> b(sizeof(pos) + sizeof(nrm) + 8, 0);
        std::memcpy(b.data(), pos, sizeof(pos));
        std::memcpy(b.data() + 36, nrm, sizeof(nrm));
        std::memcpy(b.data() + 72, idx, sizeof(idx));
        return b;
    }
};

json gltfFor(const Tri& t) {
    auto b = t.bytes();
    return json{{"asset", {{"version", "2.0"}}},
                {"scene", 0},
                {"scenes", {{{"nodes", {0}}}}},
                {"nodes", {{{"mesh", 0}}}},
                {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}}}}}}},
                {"buffers", {{{"byteLength", b.size()}, {"uri", "data:application/octet-stream;base64," + test::base64(b)}}}},
                {"bufferViews",
                 {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                  {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 36}},
                  {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", 6}}}},
                {"accessors",
                 {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {1, 1, 0}}},
                  {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
                  {{"bufferView", 2}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}}}};
}

std::string write(const std::filesystem::path& dir, const std::string& name, const std::string& text) {
    auto p = (dir / name).string();
    std::ofstream(p) << text;
    return p;
}

// Loads and returns the error message ("" when it loaded).
std::string loadError(const std::string& path) {
    try {
        scene::loadGltf(path);
        return "";
    } catch (const scene::SceneError& e) {
        return e.what();
    }
}

void expectError(const std::string& path, const std::string& fragment) {
    std::string err = loadError(path);
    ASSERT_FALSE(err.empty()) << "expected an error for " << path;
    EXPECT_NE(err.find(path), std::string::npos) << err;  // names the file
    EXPECT_NE(err.find(fragment), std::string::npos) << err;
}

}  // namespace

TEST(SceneLoader, ValidTriangleLoadsWithTangents) {
    auto dir = test::tempDir("gltf");
    auto s = scene::loadGltf(write(dir, "ok.gltf", gltfFor(Tri{}).dump()));
    ASSERT_EQ(s.triangleCount(), 1u);
    for (const auto& v : s.vertices) {
        EXPECT_NEAR(glm::length(glm::vec3(v.tangent)), 1.0f, 1e-5f);
        EXPECT_NEAR(glm::dot(glm::vec3(v.tangent), v.normal), 0.0f, 1e-5f);
    }
}

TEST(SceneLoader, DracoIsRefused) {
    auto dir = test::tempDir("gltf");
    json j = gltfFor(Tri{});
    j["extensionsUsed"] = {"KHR_draco_mesh_compression"};
    j["extensionsRequired"] = {"KHR_draco_mesh_compression"};
    expectError(write(dir, "draco.gltf", j.dump()), "KHR_draco_mesh_compression");
}

TEST(SceneLoader, OutOfRangeIndexIsRefused) {
    auto dir = test::tempDir("gltf");
    Tri t;
    t.idx[2] = 7;
    expectError(write(dir, "index.gltf", gltfFor(t).dump()), "out of range");
}

TEST(SceneLoader, InfinitePositionIsRefused) {
    auto dir = test::tempDir("gltf");
    Tri t;
    t.pos[4] = std::numeric_limits<float>::infinity();
    expectError(write(dir, "inf.gltf", gltfFor(t).dump()), "non-finite position");
}

TEST(SceneLoader, BadNormalsAreRepairedNotPropagated) {
    auto dir = test::tempDir("gltf");
    Tri t;
    for (float& n : t.nrm) n = 0;
    t.nrm[4] = std::numeric_limits<float>::quiet_NaN();
    auto s = scene::loadGltf(write(dir, "badnormals.gltf", gltfFor(t).dump()));
    for (const auto& v : s.vertices) {
        EXPECT_NEAR(glm::length(v.normal), 1.0f, 1e-5f);
        EXPECT_NEAR(std::abs(v.normal.z), 1.0f, 1e-5f);  // regenerated from the triangle
    }
}

TEST(SceneLoader, WithoutNormalsEachTriangleIsFlatShaded) {
    // A quad folded along its diagonal, the two triangles sharing two vertices, no NORMAL: the
    // glTF specification asks for flat normals, so the shared vertices must not average them.
    auto dir = test::tempDir("gltf");
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 1};
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::vector<unsigned char> b(sizeof pos + sizeof idx);
    std::memcpy(b.data(), pos, sizeof pos);
    std::memcpy(b.data() + sizeof pos, idx, sizeof idx);
    json j = gltfFor(Tri{});
    j["meshes"][0]["primitives"][0]["attributes"] = {{"POSITION", 0}};
    j["buffers"][0] = {{"byteLength", b.size()},
                       {"uri", "data:application/octet-stream;base64," + test::base64(b)}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", sizeof pos}},
                        {{"buffer", 0}, {"byteOffset", sizeof pos}, {"byteLength", sizeof idx}}};
    j["accessors"] = {
        {{"bufferView", 0},
         {"componentType", 5126},
         {"count", 4},
         {"type", "VEC3"},
         {"min", {0, 0, 0}},
         {"max", {1, 1, 1}}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}};
    j["meshes"][0]["primitives"][0]["indices"] = 1;
    auto s = scene::loadGltf(write(dir, "nonormals.gltf", j.dump()));
    ASSERT_EQ(s.triangleCount(), 2u);
    const glm::vec3 faceA(0, 0, 1), faceB = glm::normalize(glm::vec3(1, -1, 1));
    for (std::size_t t = 0; t < 2; ++t)
        for (int k = 0; k < 3; ++k) {
            const glm::vec3 n = s.vertices[s.indices[3 * t + k]].normal;
            const glm::vec3 face = t == 0 ? faceA : faceB;
            EXPECT_NEAR(glm::dot(n, face), 1.0f, 1e-5f)
                << "triangle " << t << " vertex " << k << ": " << n.x << " " << n.y << " " << n.z;
        }
}

TEST(SceneLoader, ACountItsBufferCannotHoldIsMalformedNotOverALimit) {
    // 2^62 vertices in a 36-byte view: no --max-triangles could admit it, so the error must
    // name the accessor, not ask for a higher limit.
    auto dir = test::tempDir("gltf");
    json j = gltfFor(Tri{});
    j["accessors"][0]["count"] = std::uint64_t(1) << 62;
    const std::string path = write(dir, "wrap.gltf", j.dump());
    const std::string err = loadError(path);
    EXPECT_NE(err.find("accessors[0]"), std::string::npos) << err;
    EXPECT_NE(err.find("read past the end"), std::string::npos) << err;
    EXPECT_EQ(err.find("over the limit"), std::string::npos) << err;
}

TEST(SceneLoader, UriOutsideTheSceneFolderIsRefused) {
    auto dir = test::tempDir("gltf");
    std::filesystem::create_directories(dir / "scene");
    auto b = Tri{}.bytes();
    std::ofstream(dir / "secret.bin", std::ios::binary).write(reinterpret_cast<const char*>(b.data()), long(b.size()));
    json j = gltfFor(Tri{});
    j["buffers"][0]["uri"] = "../secret.bin";  // exists, but outside: must not be read
    std::string err = loadError(write(dir / "scene", "escape.gltf", j.dump()));
    EXPECT_NE(err.find("outside the scene folder"), std::string::npos) << err;
    j["buffers"][0]["uri"] = "/etc/passwd";
    err = loadError(write(dir / "scene", "absolute.gltf", j.dump()));
    EXPECT_FALSE(err.empty());
}

TEST(SceneLoader, MissingTextureIsAClearError) {
    auto dir = test::tempDir("gltf");
    json j = gltfFor(Tri{});
    j["images"] = {{{"uri", "missing.png"}}};
    j["textures"] = {{{"source", 0}}};
    j["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    j["meshes"][0]["primitives"][0]["material"] = 0;
    std::string err = loadError(write(dir, "tex.gltf", j.dump()));
    EXPECT_NE(err.find("tex.gltf"), std::string::npos) << err;
    EXPECT_NE(err.find("missing.png"), std::string::npos) << err;
}

TEST(SceneLoader, AccessorPastItsBufferIsRefused) {
    auto dir = test::tempDir("gltf");
    json j = gltfFor(Tri{});
    j["accessors"][0]["count"] = 300;
    std::string err = loadError(write(dir, "past.gltf", j.dump()));
    EXPECT_FALSE(err.empty());
    EXPECT_NE(err.find("past.gltf"), std::string::npos) << err;
}

TEST(SceneLoader, NotGltfAndMissingFileAreClearErrors) {
    auto dir = test::tempDir("gltf");
    expectError(write(dir, "garbage.gltf", "{ this is not json"), "not a loadable glTF");
    expectError((dir / "nothing.glb").string(), "no such file");
    expectError(write(dir, "truncated.glb", "glTF\x02\0\0\0"), "not a loadable glTF");
}

TEST(SceneLoader, SceneWithoutTrianglesIsRefused) {
    auto dir = test::tempDir("gltf");
    json j = gltfFor(Tri{});
    j["meshes"][0]["primitives"][0]["mode"] = 1;  // lines only
    expectError(write(dir, "lines.gltf", j.dump()), "no triangles");
}

TEST(SceneWriter, SaveThenLoadKeepsGeometryMaterialsImagesAndExtras) {
    auto dir = test::tempDir("writer");
    scene::Scene s;
    s.images.push_back({2, 2, std::vector<std::uint8_t>(16, 200), true});
    s.images.push_back({2, 2, std::vector<std::uint8_t>(16, 90), false});
    scene::Material stone;
    stone.roughness = 0.25f;
    stone.albedoImage = 0;
    stone.heightImage = 1;
    stone.uvScale = 3.0f;
    stone.heightToRoughness = 0.4f;
    scene::addMesh(s, "quad", {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}, {0, 2, 1, 0, 3, 2}, stone);
    for (const char* ext : {".glb", ".gltf"}) {
        std::string path = (dir / (std::string("rt") + ext)).string();
        scene::saveGltf(s, path);
        auto back = scene::loadGltf(path);
        ASSERT_EQ(back.triangleCount(), 2u) << ext;
        EXPECT_EQ(back.bounds.max, glm::vec3(1, 0, 1));
        const auto& m = back.materials[back.meshes[0].material];
        EXPECT_FLOAT_EQ(m.roughness, 0.25f);
        EXPECT_FLOAT_EQ(m.uvScale, 3.0f);
        EXPECT_FLOAT_EQ(m.heightToRoughness, 0.4f);
        ASSERT_GE(m.albedoImage, 0);
        ASSERT_GE(m.heightImage, 0);
        EXPECT_EQ(back.images[m.albedoImage].rgba8, s.images[0].rgba8);  // PNG: lossless
        EXPECT_EQ(back.images[m.heightImage].rgba8, s.images[1].rgba8);
        EXPECT_TRUE(back.images[m.albedoImage].srgb);
    }
}

TEST(SceneWriter, SaveThenLoadKeepsTheGltfMaterialModelColoursAndTransforms) {
    auto dir = test::tempDir("writer_pbr");
    scene::Scene s;
    for (int i = 0; i < 4; ++i)
        s.images.push_back({2, 2, std::vector<std::uint8_t>(16, 40 * i), false});
    auto m = test::gltfMaterial({0.5f, 0.25f, 1.0f, 0.75f}, 0.6f, 0.3f);
    m.albedoImage = 0;
    m.metallicRoughnessImage = 1;
    m.occlusionImage = 2;
    m.occlusionStrength = 0.5f;
    m.emissiveImage = 3;
    m.emissive = {1.0f, 0.5f, 0.0f};
    m.normalImage = 1;
    m.normalScale = 0.3f;
    m.alphaMode = scene::AlphaMode::Mask;
    m.alphaCutoff = 0.3f;
    m.doubleSided = false;
    m.albedoUv.offset = {0.5f, 0.25f};
    m.albedoUv.scale = {2.0f, 3.0f};
    m.albedoUv.rotation = 0.5f;
    const glm::vec4 red(1, 0, 0, 1);
    test::addQuad(s, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, m, {red, red, red, red});
    const auto path = (dir / "pbr.glb").string();
    scene::saveGltf(s, path);
    auto back = scene::loadGltf(path);
    const auto& b = back.materials[back.meshes[0].material];
    EXPECT_TRUE(b.perceptualRoughness) << "no Bodhi extras: glTF's perceptual roughness";
    EXPECT_EQ(b.baseColor, m.baseColor);
    EXPECT_FLOAT_EQ(b.metallic, 0.6f);
    EXPECT_FLOAT_EQ(b.roughness, 0.3f);
    EXPECT_GE(b.metallicRoughnessImage, 0);
    EXPECT_GE(b.occlusionImage, 0);
    EXPECT_FLOAT_EQ(b.occlusionStrength, 0.5f);
    EXPECT_GE(b.emissiveImage, 0);
    EXPECT_EQ(b.emissive, m.emissive);
    EXPECT_FLOAT_EQ(b.normalScale, 0.3f);
    EXPECT_EQ(b.alphaMode, scene::AlphaMode::Mask);
    EXPECT_FLOAT_EQ(b.alphaCutoff, 0.3f);
    EXPECT_FALSE(b.doubleSided);
    EXPECT_EQ(b.albedoUv.offset, m.albedoUv.offset);
    EXPECT_EQ(b.albedoUv.scale, m.albedoUv.scale);
    EXPECT_FLOAT_EQ(b.albedoUv.rotation, 0.5f);
    ASSERT_EQ(back.colors.size(), back.vertices.size());
    EXPECT_EQ(back.colors[0], red);
    // A Bodhi material (the default Material) keeps its slope roughness and both faces.
    scene::Scene own;
    scene::addMesh(own, "tri", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}, scene::Material{});
    scene::saveGltf(own, (dir / "own.gltf").string());
    auto ownBack = scene::loadGltf((dir / "own.gltf").string());
    EXPECT_FALSE(ownBack.materials[0].perceptualRoughness);
    EXPECT_TRUE(ownBack.materials[0].doubleSided);
}
