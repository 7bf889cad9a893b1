// The loader against hostile and unusual glTF files written by the tests themselves: each refusal
// rule gives one line naming the file, the element and the rule, at a bounded cost; strips, fans,
// sparse accessors, mirrored nodes and the material model load as glTF 2.0 says.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "codec/ImageCodec.h"
#include "renderer/scene/Scene.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using nlohmann::json;

namespace {

// A glTF under construction: one binary buffer (embedded as a data URI) plus JSON.
struct Gltf {
    std::vector<unsigned char> bin;
    json j = {{"asset", {{"version", "2.0"}}}, {"scene", 0},
              {"scenes", {{{"nodes", {0}}}}},  {"nodes", {{{"mesh", 0}}}},
              {"meshes", json::array()},       {"bufferViews", json::array()},
              {"accessors", json::array()}};

    // Appends raw bytes as a bufferView; returns its index.
    int view(const void* data, std::size_t bytes) {
        while (bin.size() % 4) bin.push_back(0);
        j["bufferViews"].push_back(
            {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}});
        const auto* p = static_cast<const unsigned char*>(data);
        bin.insert(bin.end(), p, p + bytes);
        return int(j["bufferViews"].size() - 1);
    }
    int accessor(int bufferView, int componentType, std::size_t count, const char* type) {
        json a = {{"componentType", componentType}, {"count", count}, {"type", type}};
        if (bufferView >= 0) a["bufferView"] = bufferView;
        j["accessors"].push_back(a);
        return int(j["accessors"].size() - 1);
    }
    int positions(const std::vector<glm::vec3>& p) {
        return accessor(view(p.data(), p.size() * 12), 5126, p.size(), "VEC3");
    }
    int indices(const std::vector<std::uint16_t>& i) {
        return accessor(view(i.data(), i.size() * 2), 5123, i.size(), "SCALAR");
    }
    // A mesh of one primitive; returns the mesh index.
    int mesh(int position, int indexAccessor = -1, int mode = 4) {
        json prim = {{"attributes", {{"POSITION", position}}}, {"mode", mode}};
        if (indexAccessor >= 0) prim["indices"] = indexAccessor;
        j["meshes"].push_back({{"primitives", {prim}}});
        return int(j["meshes"].size() - 1);
    }
    std::string write(const std::filesystem::path& dir, const std::string& name) {
        json out = j;
        out["buffers"] = {{{"byteLength", bin.size()},
                           {"uri", "data:application/octet-stream;base64," + test::base64(bin)}}};
        auto p = (dir / name).string();
        std::ofstream(p) << out.dump();
        return p;
    }
};

Gltf oneTriangle() {
    Gltf g;
    g.mesh(g.positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
    return g;
}

std::string loadError(const std::string& path, const core::SceneLimits& limits = {}) {
    try {
        scene::loadGltf(path, limits);
        return "";
    } catch (const scene::SceneError& e) {
        return e.what();
    }
}

// The refusal is one line, names the file and contains every fragment.
void expectRefused(const std::string& path, std::initializer_list<std::string> fragments,
                   const core::SceneLimits& limits = {}) {
    std::string err = loadError(path, limits);
    ASSERT_FALSE(err.empty()) << "expected " << path << " to be refused";
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    EXPECT_EQ(err.rfind(path, 0), 0u) << err;
    for (const auto& f : fragments)
        EXPECT_NE(err.find(f), std::string::npos) << "'" << f << "' not in: " << err;
}

glm::vec3 faceNormal(const scene::Scene& s, std::size_t tri) {
    const auto& a = s.vertices[s.indices[tri * 3]].position;
    const auto& b = s.vertices[s.indices[tri * 3 + 1]].position;
    const auto& c = s.vertices[s.indices[tri * 3 + 2]].position;
    return glm::normalize(glm::cross(b - a, c - a));
}

// A minimal PNG whose header claims w x h (stb reads the size from IHDR; no pixel data follows).
std::vector<unsigned char> pngHeader(std::uint32_t w, std::uint32_t h) {
    std::vector<unsigned char> p = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n',
                                    0,    0,   0,   13,  'I',  'H',  'D',  'R'};
    for (std::uint32_t v : {w, h})
        for (int s = 24; s >= 0; s -= 8) p.push_back((v >> s) & 0xff);
    p.insert(p.end(),
             {8, 6, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82});
    return p;
}

}  // namespace

TEST(GltfLimits, AnAccessorWhoseSizeArithmeticWrapsIsRefusedNotRead) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    // 2^60 elements, stride 16, offset 16: 16 * (2^60 - 1) + 12 + 16 wraps to 12 in 64 bits, which
    // an unchecked sum would find inside the 36-byte view.
    g.j["bufferViews"][0]["byteStride"] = 16;
    g.j["accessors"][0]["count"] = 1ull << 60;
    g.j["accessors"][0]["byteOffset"] = 16;
    core::SceneLimits huge;
    huge.triangles = 1ull << 62;
    huge.nodeInstances = 1ull << 62;
    expectRefused(g.write(dir, "wrap.gltf"), {"accessors[0]", "past the end of bufferViews[0]"},
                  huge);
}

TEST(GltfLimits, ABufferViewPastItsBufferIsRefused) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["bufferViews"][0]["byteOffset"] = 18446744073709551000.0;  // ~2^64: offset + length wraps
    std::string err = loadError(g.write(dir, "view.gltf"));
    EXPECT_FALSE(err.empty());
    EXPECT_NE(err.find("view.gltf"), std::string::npos) << err;
}

TEST(GltfLimits, AnInstancingBombOfTwoToTheFortyIsRefusedInMilliseconds) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    // Node i has node i+1 twice as its children: 41 nodes expand to 2^40 leaf instances.
    g.j["nodes"] = json::array();
    for (int i = 0; i < 40; ++i) g.j["nodes"].push_back({{"children", {i + 1, i + 1}}});
    g.j["nodes"].push_back({{"mesh", 0}});
    auto path = g.write(dir, "bomb.gltf");
    EXPECT_LT(std::filesystem::file_size(path), 2000u);
    auto t0 = std::chrono::steady_clock::now();
    expectRefused(path, {"--max-node-instances", "over the limit of 100000"});
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST(GltfLimits, TheNodeInstanceLimitIsAFlagNotAConstant) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["nodes"] = {{{"children", json::array()}}};
    for (int i = 1; i <= 20; ++i) {
        g.j["nodes"][0]["children"].push_back(i);
        g.j["nodes"].push_back({{"mesh", 0}, {"translation", {i * 2.0, 0, 0}}});
    }
    auto path = g.write(dir, "wide.gltf");
    core::SceneLimits small;
    small.nodeInstances = 10;
    expectRefused(path, {"nodes[", "instance 11", "over the limit of 10", "--max-node-instances"},
                  small);
    small.nodeInstances = 21;
    EXPECT_EQ(scene::loadGltf(path, small).triangleCount(), 20u);
}

TEST(GltfLimits, TrianglesAreCountedAcrossInstancesBeforeDecoding) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["nodes"] = {{{"children", {1, 2, 3}}},
                    {{"mesh", 0}},
                    {{"mesh", 0}, {"translation", {2, 0, 0}}},
                    {{"mesh", 0}, {"translation", {4, 0, 0}}}};
    auto path = g.write(dir, "three.gltf");
    core::SceneLimits l;
    l.triangles = 2;
    expectRefused(path, {"nodes[3]", "triangles to 3", "--max-triangles"}, l);
    l.triangles = 3;
    EXPECT_EQ(scene::loadGltf(path, l).triangleCount(), 3u);
}

TEST(GltfLimits, AHugePngIsRefusedFromItsHeaderBeforeDecoding) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    // The 12000^2 PNG took 16.5 s and 1.4 GB to decode; the header alone is refused.
    g.j["images"] = {{{"uri", "data:image/png;base64," + test::base64(pngHeader(12000, 12000))}}};
    auto t0 = std::chrono::steady_clock::now();
    expectRefused(g.write(dir, "bigpng.gltf"), {"images[0]", "12000x12000", "--max-image-pixels"});
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST(GltfLimits, AllImagesTogetherHaveAPixelBudget) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    auto bytes = codec::encodePng(std::vector<std::uint8_t>(100 * 100 * 4, 128), 100, 100);
    auto png = test::base64({bytes.begin(), bytes.end()});
    g.j["images"] = {{{"uri", "data:image/png;base64," + png}},
                     {{"uri", "data:image/png;base64," + png}}};
    core::SceneLimits l;
    l.texturePixels = 15000;
    expectRefused(g.write(dir, "twopng.gltf"),
                  {"images[1]", "20000 pixels", "--max-texture-pixels"}, l);
    l.texturePixels = 20000;
    EXPECT_EQ(scene::loadGltf(g.write(dir, "twopng.gltf"), l).images.size(), 2u);
}

TEST(GltfLimits, AFileOverTheByteLimitIsRefusedBeforeParsing) {
    auto dir = test::tempDir("gltf-limits");
    auto path = oneTriangle().write(dir, "bytes.gltf");
    core::SceneLimits l;
    l.fileBytes = 100;
    expectRefused(path, {"over the limit of 100", "--max-scene-bytes"}, l);
}

TEST(GltfLimits, AMissingBinIsMissingNotOutsideTheFolder) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    auto path = g.write(dir, "nobin.gltf");
    json j = json::parse(std::ifstream(path));
    j["buffers"][0]["uri"] = "gone.bin";
    std::ofstream(path) << j.dump();
    expectRefused(path, {"buffers[0].uri 'gone.bin' is missing"});
    EXPECT_EQ(loadError(path).find("outside"), std::string::npos);
}

TEST(GltfLimits, DracoIsNamedEvenWhenItsAccessorsHaveNoBufferView) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g;
    int pos = g.accessor(-1, 5126, 3, "VEC3");  // Draco files leave the decoded data to the decoder
    g.mesh(pos);
    g.j["meshes"][0]["primitives"][0]["extensions"] = {
        {"KHR_draco_mesh_compression", {{"bufferView", 0}, {"attributes", {{"POSITION", 0}}}}}};
    g.j["extensionsUsed"] = {"KHR_draco_mesh_compression"};  // used, not required
    std::uint8_t blob[4] = {1, 2, 3, 4};
    g.view(blob, 4);
    expectRefused(g.write(dir, "draco.gltf"),
                  {"meshes[0].primitives[0]", "KHR_draco_mesh_compression"});
}

TEST(GltfLimits, ARequiredExtensionBodhiLacksIsRefusedByName) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["extensionsUsed"] = {"EXT_made_up_extension"};
    g.j["extensionsRequired"] = {"EXT_made_up_extension"};
    expectRefused(g.write(dir, "ext.gltf"),
                  {"extensionsRequired", "EXT_made_up_extension", "does not implement"});
    g.j["extensionsUsed"] = {"KHR_texture_transform"};
    g.j["extensionsRequired"] = {"KHR_texture_transform"};
    EXPECT_EQ(loadError(g.write(dir, "ext2.gltf")), "");
}

TEST(GltfLimits, SchemaTypeErrorsNameTheirPath) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["scene"] = "hello";
    expectRefused(g.write(dir, "scene.gltf"),
                  {"scene: expected a non-negative integer, got a string"});
    g = oneTriangle();
    g.j["meshes"][0]["primitives"][0]["indices"] = -1;
    expectRefused(g.write(dir, "neg.gltf"), {"meshes[0].primitives[0].indices", "got -1"});
    g = oneTriangle();
    g.j["nodes"][0]["name"] = 42;
    expectRefused(g.write(dir, "name.gltf"), {"nodes[0].name: expected a string"});
}

TEST(GltfLimits, ANodeCycleIsRefusedAsACycle) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["nodes"] = {{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}};
    expectRefused(g.write(dir, "cycle.gltf"), {"nodes[0] is its own ancestor"});
}

TEST(GltfLimits, TriangleStripsBecomeListsWithConsistentWinding) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g;
    // A zig-zag strip in the z = 0 plane, counter-clockwise seen from +z: 4 vertices, 2 triangles.
    g.mesh(g.positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}), -1, 5);
    auto s = scene::loadGltf(g.write(dir, "strip.gltf"));
    ASSERT_EQ(s.triangleCount(), 2u);
    for (std::size_t t = 0; t < 2; ++t)
        EXPECT_NEAR(faceNormal(s, t).z, 1.0f, 1e-6f) << "triangle " << t;
    // Indexed, 6 indices: 4 triangles.
    Gltf h;
    h.mesh(h.positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}, {1, 2, 0}}),
           h.indices({0, 1, 2, 3, 4, 5}), 5);
    auto s2 = scene::loadGltf(h.write(dir, "strip2.gltf"));
    ASSERT_EQ(s2.triangleCount(), 4u);
    for (std::size_t t = 0; t < 4; ++t)
        EXPECT_NEAR(faceNormal(s2, t).z, 1.0f, 1e-6f) << "triangle " << t;
}

TEST(GltfLimits, TriangleFansBecomeListsAroundTheFirstVertex) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g;
    // Centre then a counter-clockwise rim: 5 vertices, 3 triangles, all sharing vertex 0.
    g.mesh(g.positions({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {-1, 1, 0}}), -1, 6);
    auto s = scene::loadGltf(g.write(dir, "fan.gltf"));
    ASSERT_EQ(s.triangleCount(), 3u);
    for (std::size_t t = 0; t < 3; ++t) {
        EXPECT_NEAR(faceNormal(s, t).z, 1.0f, 1e-6f) << "triangle " << t;
        bool hasCentre = false;
        for (int k = 0; k < 3; ++k)
            hasCentre |= s.vertices[s.indices[t * 3 + k]].position == glm::vec3(0);
        EXPECT_TRUE(hasCentre) << "triangle " << t;
    }
}

TEST(GltfLimits, SparseAccessorsReplaceTheirBaseValues) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g;
    int pos = g.positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}});
    std::uint16_t idx[2] = {1, 3};
    glm::vec3 vals[2] = {{5, 0, 0}, {5, 5, 0}};
    int iv = g.view(idx, sizeof(idx)), vv = g.view(vals, sizeof(vals));
    g.j["accessors"][pos]["sparse"] = {{"count", 2},
                                       {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                       {"values", {{"bufferView", vv}}}};
    g.mesh(pos, g.indices({0, 1, 2, 2, 1, 3}));
    auto s = scene::loadGltf(g.write(dir, "sparse.gltf"));
    // Read through the indices: without NORMAL each triangle has its own (flat) vertices.
    const glm::vec3 base[4] = {{0, 0, 0}, {5, 0, 0}, {0, 1, 0}, {5, 5, 0}};
    const int corner[6] = {0, 1, 2, 2, 1, 3};
    ASSERT_EQ(s.indices.size(), 6u);
    for (int k = 0; k < 6; ++k)
        EXPECT_EQ(s.vertices[s.indices[k]].position, base[corner[k]]) << "corner " << k;

    // Without a bufferView the base is zeros; an index past the count is refused.
    Gltf z;
    int zp = z.accessor(-1, 5126, 3, "VEC3");
    glm::vec3 two[2] = {{1, 0, 0}, {0, 1, 0}};
    std::uint16_t at[2] = {1, 2};
    int ziv = z.view(at, sizeof(at)), zvv = z.view(two, sizeof(two));
    z.j["accessors"][zp]["sparse"] = {{"count", 2},
                                      {"indices", {{"bufferView", ziv}, {"componentType", 5123}}},
                                      {"values", {{"bufferView", zvv}}}};
    z.mesh(zp);
    auto sz = scene::loadGltf(z.write(dir, "sparse0.gltf"));
    EXPECT_EQ(sz.vertices[0].position, glm::vec3(0));
    EXPECT_EQ(sz.vertices[2].position, glm::vec3(0, 1, 0));
    at[1] = 7;
    z.bin = {};
    z.j["bufferViews"] = json::array();
    z.view(at, sizeof(at));
    z.view(two, sizeof(two));
    expectRefused(z.write(dir, "sparse7.gltf"),
                  {"accessors[0].sparse.indices[1] = 7", "out of range"});
}

TEST(GltfLimits, AMirroringNodeKeepsFacesFrontFacing) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();  // counter-clockwise from +z
    g.j["nodes"][0]["scale"] = {-1, 1, 1};
    auto s = scene::loadGltf(g.write(dir, "mirror.gltf"));
    // Mirrored in x the triangle still faces +z, so its winding must be reversed.
    EXPECT_NEAR(faceNormal(s, 0).z, 1.0f, 1e-6f);
}

TEST(GltfLimits, ExtremeTransformsAreRefusedOrRecentredNeverBlank) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g = oneTriangle();
    g.j["nodes"][0]["scale"] = {0, 0, 0};
    expectRefused(g.write(dir, "zero.gltf"), {"one point"});
    g.j["nodes"][0]["scale"] = {1e38, 1e38, 1e38};
    expectRefused(g.write(dir, "huge.gltf"), {"units across"});
    g.j["nodes"][0]["scale"] = {1e300, 1e300, 1e300};
    expectRefused(g.write(dir, "inf.gltf"), {"units across"});
    g.j["nodes"][0]["scale"] = {1, 1, 1};
    g.j["nodes"][0]["translation"] = {1e5, 0, 0};
    auto s = scene::loadGltf(g.write(dir, "far.gltf"));
    // Re-centred: the triangle keeps its exact shape in float, and the origin says where it was.
    EXPECT_NEAR(s.origin.x, 1e5 + 0.5, 1e-9);
    EXPECT_NEAR(s.bounds.max.x - s.bounds.min.x, 1.0f, 1e-6f);
    g.j["nodes"][0]["translation"] = {0, 0, 0};
    g.j["nodes"][0]["scale"] = {1e-3, 1e-3, 1e-3};  // a 1 mm model loads as is
    auto mm = scene::loadGltf(g.write(dir, "mm.gltf"));
    EXPECT_NEAR(mm.bounds.max.x, 1e-3f, 1e-9f);
    EXPECT_EQ(mm.origin, glm::dvec3(0));
}

TEST(GltfLimits, MaterialsCarryTheMetallicRoughnessModel) {
    auto dir = test::tempDir("gltf-limits");
    Gltf g;
    int pos = g.positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    float rgb[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    int col = g.accessor(g.view(rgb, sizeof(rgb)), 5126, 3, "VEC3");
    g.mesh(pos);
    g.j["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = col;
    g.j["meshes"][0]["primitives"][0]["material"] = 0;
    std::vector<std::uint8_t> px = {10, 20, 30, 255, 40, 50, 60, 255};
    auto png = codec::encodePng(px, 2, 1);
    g.j["images"] = {{{"uri", "data:image/png;base64," + test::base64({png.begin(), png.end()})}}};
    g.j["textures"] = {{{"source", 0}}};
    g.j["extensionsUsed"] = {"KHR_texture_transform"};
    g.j["materials"] = {{{"pbrMetallicRoughness",
                          {{"baseColorFactor", {0.5, 0.25, 1.0, 0.75}},
                           {"metallicFactor", 0.3},
                           {"roughnessFactor", 0.6},
                           {"metallicRoughnessTexture", {{"index", 0}}}}},
                         {"emissiveFactor", {1, 0.5, 0}},
                         {"alphaMode", "MASK"},
                         {"alphaCutoff", 0.4},
                         {"doubleSided", false},
                         {"occlusionTexture", {{"index", 0}, {"strength", 0.5}}},
                         {"normalTexture",
                          {{"index", 0},
                           {"scale", 2.0},
                           {"extensions",
                            {{"KHR_texture_transform",
                              {{"offset", {0.5, 0}}, {"scale", {2, 3}}, {"rotation", 0.25}}}}}}}}};
    auto s = scene::loadGltf(g.write(dir, "mat.gltf"));
    const auto& m = s.materials[s.meshes[0].material];
    EXPECT_FLOAT_EQ(m.baseColor.g, 0.25f);
    EXPECT_FLOAT_EQ(m.baseColor.a, 0.75f);
    EXPECT_FLOAT_EQ(m.metallic, 0.3f);
    EXPECT_FLOAT_EQ(m.roughness, 0.6f);
    EXPECT_EQ(m.emissive, glm::vec3(1, 0.5f, 0));
    EXPECT_EQ(m.alphaMode, scene::AlphaMode::Mask);
    EXPECT_FLOAT_EQ(m.alphaCutoff, 0.4f);
    EXPECT_FALSE(m.doubleSided);
    EXPECT_EQ(m.metallicRoughnessImage, 0);
    EXPECT_EQ(m.occlusionImage, 0);
    EXPECT_FLOAT_EQ(m.occlusionStrength, 0.5f);
    EXPECT_FLOAT_EQ(m.normalScale, 2.0f);
    EXPECT_EQ(m.normalUv.offset, glm::vec2(0.5f, 0));
    EXPECT_EQ(m.normalUv.scale, glm::vec2(2, 3));
    EXPECT_FLOAT_EQ(m.normalUv.rotation, 0.25f);
    EXPECT_TRUE(m.albedoUv.identity());
    ASSERT_EQ(s.images.size(), 1u);
    EXPECT_EQ(s.images[0].width, 2);
    EXPECT_EQ(s.images[0].rgba8[4], 40);
    ASSERT_EQ(s.colors.size(), s.vertices.size());
    EXPECT_EQ(s.colors[0], glm::vec4(1, 0, 0, 1));
    EXPECT_EQ(s.colors[2], glm::vec4(0, 0, 1, 1));
}

TEST(GltfLimits, TextureTransformFollowsTheExtensionsMatrix) {
    scene::UvTransform t;
    t.offset = {0.5f, 0.0f};
    t.scale = {2.0f, 3.0f};
    t.rotation = 1.5707963f;  // 90 degrees
    glm::vec3 uv = t.matrix() * glm::vec3(1, 0, 1);
    // KHR_texture_transform: scale (1,0) -> (2,0); rotate 90 degrees -> (0,-2); offset -> (0.5,-2).
    EXPECT_NEAR(uv.x, 0.5f, 1e-5f);
    EXPECT_NEAR(uv.y, -2.0f, 1e-5f);
    EXPECT_TRUE(scene::UvTransform{}.identity());
}

// A GLB whose image bufferView claims more bytes than the BIN chunk holds would make the PNG
// decoder (inside tinygltf's image callback) read past the buffer (a fuzz_gltf input, under ASan).
TEST(GltfLimits, AnImageBufferViewPastTheBinChunkIsRefusedBeforeDecoding) {
    const std::string path = std::string(BODHI_TEST_DATA_DIR) + "/fuzz_image_view_past_bin.glb";
    expectRefused(path, {"images[0]", "past the end of buffers[0]"});
}
