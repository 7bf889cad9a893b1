// The glTF loader's stages one at a time (renderer/scene/gltf/): each part's refusals and results
// on hand-built input, without going through a whole file.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "renderer/scene/gltf/Accessors.h"
#include "renderer/scene/gltf/Materials.h"
#include "renderer/scene/gltf/NodeTree.h"
#include "renderer/scene/gltf/Placement.h"
#include "renderer/scene/gltf/Preflight.h"
#include "renderer/scene/gltf/Primitives.h"

using namespace bodhi::scene;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string refusal(const std::function<void()>& f) {
    try {
        f();
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

// A model with one buffer holding `bytes` and one bufferView over all of it.
tinygltf::Model modelWith(const std::vector<unsigned char>& bytes, int stride = 0) {
    tinygltf::Model m;
    m.buffers.emplace_back();
    m.buffers[0].data = bytes;
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteLength = bytes.size();
    bv.byteStride = size_t(stride);
    m.bufferViews.push_back(bv);
    return m;
}

int addAccessor(tinygltf::Model& m, int type, int componentType, size_t count, size_t offset = 0) {
    tinygltf::Accessor a;
    a.bufferView = 0;
    a.type = type;
    a.componentType = componentType;
    a.count = count;
    a.byteOffset = offset;
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
}

template <class T>
std::vector<unsigned char> bytesOf(std::initializer_list<T> v) {
    std::vector<unsigned char> b(v.size() * sizeof(T));
    std::memcpy(b.data(), std::data(v), b.size());
    return b;
}

}  // namespace

// ---- Preflight -------------------------------------------------------------------------------

TEST(GltfPreflight, RefusesAPropertyOfTheWrongTypeByItsPath) {
    json j = {{"asset", {{"version", "2.0"}}}, {"meshes", {{{"primitives", {{{"mode", "4"}}}}}}}};
    EXPECT_EQ(
        refusal([&] { gltf::checkTypes(j, "", "f.gltf", 0); }),
        "f.gltf: meshes[0].primitives[0].mode: expected a non-negative integer, got a string");
    j["meshes"][0]["primitives"][0]["mode"] = 4;
    j["extras"] = {{"mode", "anything"}};  // extras are free
    EXPECT_EQ(refusal([&] { gltf::checkTypes(j, "", "f.gltf", 0); }), "");
}

TEST(GltfPreflight, RefusesRequiredCompressionByNameBeforeTheVersion) {
    const json j = {{"extensionsRequired", {"KHR_draco_mesh_compression"}},
                    {"asset", json::object()}};
    EXPECT_NE(refusal([&] {
                  gltf::preflight("f.gltf", j, fs::temp_directory_path());
              }).find("KHR_draco_mesh_compression (compressed meshes)"),
              std::string::npos);
    const json v1 = {{"asset", {{"version", "1.0"}}}};
    EXPECT_EQ(refusal([&] { gltf::preflight("f.gltf", v1, fs::temp_directory_path()); }),
              "f.gltf: asset.version is '1.0'; Bodhi reads glTF 2.x");
}

TEST(GltfPreflight, CountsExternalBytesAndRefusesFilesOutsideTheFolder) {
    const fs::path dir =
        fs::temp_directory_path() / ("bodhi-preflight-" + std::to_string(getpid()));
    fs::create_directories(dir / "sub");
    std::ofstream(dir / "sub" / "a b.bin") << std::string(100, 'x');
    const json inside = {{"asset", {{"version", "2.0"}}},
                         {"buffers", {{{"uri", "sub/a%20b.bin"}}}}};
    EXPECT_EQ(gltf::preflight("s.gltf", inside, fs::canonical(dir)), 100u);
    const json outside = {{"asset", {{"version", "2.0"}}}, {"buffers", {{{"uri", "../x.bin"}}}}};
    EXPECT_NE(refusal([&] {
                  gltf::preflight("s.gltf", outside, fs::canonical(dir));
              }).find("is outside the scene folder"),
              std::string::npos);
    fs::remove_all(dir);
}

TEST(GltfPreflight, ReadsTheJsonChunkOfAGlbAndRefusesATruncatedOne) {
    std::vector<char> glb(20 + 8);
    const std::uint32_t header[5] = {0x46546C67u, 2, 28, 8, 0x4E4F534Au};
    std::memcpy(glb.data(), header, 20);
    std::memcpy(glb.data() + 20, "{\"a\":1} ", 8);
    EXPECT_EQ(gltf::jsonText("s.glb", glb, true), "{\"a\":1} ");
    glb.resize(24);
    EXPECT_EQ(refusal([&] { gltf::jsonText("s.glb", glb, true); }),
              "s.glb: not a loadable glTF 2.0 file: the JSON chunk is missing or truncated");
}

// ---- Accessors -------------------------------------------------------------------------------

TEST(GltfAccessors, ReadsStridedNormalisedAndSparseData) {
    // Two elements of 2 x u16, 8 bytes apart (4 bytes of padding each).
    auto m = modelWith(bytesOf<std::uint16_t>({0, 65535, 9, 9, 65535, 0, 9, 9}), 8);
    const int a = addAccessor(m, TINYGLTF_TYPE_VEC2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, 2);
    gltf::AccessorReader rd{m, "f.gltf", false, 100};
    EXPECT_EQ(rd.read<float>(a, 2, false, "UV"), (std::vector<float>{0, 1, 1, 0}));
    // Quantized (KHR_mesh_quantization) and not `normalized`: the integers as they are.
    gltf::AccessorReader q{m, "f.gltf", true, 100};
    EXPECT_EQ(q.read<float>(a, 2, false, "UV"), (std::vector<float>{0, 65535, 65535, 0}));
}

TEST(GltfAccessors, RefusesARangePastItsBufferViewAndTooManyElements) {
    auto m = modelWith(bytesOf<float>({1, 2, 3, 4, 5, 6}));
    const int a = addAccessor(m, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, 2, 4);
    gltf::AccessorReader rd{m, "f.gltf", false, 100};
    EXPECT_EQ(refusal([&] { rd.read<float>(a, 3, false, "P"); }),
              "f.gltf: accessors[0]: 2 elements of 12 bytes, stride 12, from offset 4 read past "
              "the end of bufferViews[0] (24 bytes)");
    EXPECT_EQ(refusal([&] { gltf::checkCountFits(m, a, "f.gltf"); }).empty(), false);
    m.accessors[a].byteOffset = 0;
    gltf::AccessorReader small{m, "f.gltf", false, 1};
    EXPECT_NE(refusal([&] {
                  small.read<float>(a, 3, false, "P");
              }).find("more than the triangle limit can use (1)"),
              std::string::npos);
    EXPECT_EQ(rd.read<float>(a, 3, false, "P"), (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST(GltfAccessors, RefusesIndicesOfAFloatType) {
    auto m = modelWith(bytesOf<float>({0, 1, 2}));
    const int a = addAccessor(m, TINYGLTF_TYPE_SCALAR, TINYGLTF_COMPONENT_TYPE_FLOAT, 3);
    gltf::AccessorReader rd{m, "f.gltf", false, 100};
    EXPECT_EQ(refusal([&] { rd.read<std::uint32_t>(a, 1, true, "indices"); }),
              "f.gltf: accessors[0] (indices) has component type 5126, which glTF 2.0 does not "
              "allow there");
}

// ---- Primitives ------------------------------------------------------------------------------

TEST(GltfPrimitives, StripsAndFansBecomeListsWithTheirWinding) {
    EXPECT_EQ(gltf::toList(5, {0, 1, 2, 3}), (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2}));
    EXPECT_EQ(gltf::toList(6, {0, 1, 2, 3}), (std::vector<std::uint32_t>{1, 2, 0, 2, 3, 0}));
    EXPECT_EQ(gltf::trianglesOf(5, 4), 2u);
    EXPECT_EQ(gltf::trianglesOf(4, 7), 2u);
    EXPECT_FALSE(gltf::isTriangles(TINYGLTF_MODE_LINE));
}

TEST(GltfPrimitives, RefusesAnIndexPastTheVertices) {
    auto bytes = bytesOf<float>({0, 0, 0, 1, 0, 0, 0, 1, 0});
    const auto idx = bytesOf<std::uint16_t>({0, 1, 3});
    bytes.insert(bytes.end(), idx.begin(), idx.end());
    auto m = modelWith(bytes);
    tinygltf::Primitive prim;
    prim.attributes["POSITION"] =
        addAccessor(m, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, 3);
    prim.indices =
        addAccessor(m, TINYGLTF_TYPE_SCALAR, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, 3, 36);
    gltf::AccessorReader rd{m, "f.gltf", false, 100};
    EXPECT_EQ(refusal([&] { gltf::decodePrimitive(rd, prim, "meshes[0].primitives[0]", 1); }),
              "f.gltf: meshes[0].primitives[0]: index 3 (at 2) is out of range (the primitive has "
              "3 vertices)");
    std::memcpy(m.buffers[0].data.data() + 40, "\x02\x00", 2);
    const auto d = gltf::decodePrimitive(rd, prim, "meshes[0].primitives[0]", 1);
    EXPECT_EQ(d.idx, (std::vector<std::uint32_t>{0, 1, 2}));
    EXPECT_EQ(d.pos[1], glm::vec3(1, 0, 0));
    EXPECT_EQ(d.material, 1);  // the default material
}

// ---- Materials -------------------------------------------------------------------------------

TEST(GltfMaterials, SamplersTakeGltfEnumsAndRefuseOthers) {
    tinygltf::Model m;
    m.images.emplace_back();
    tinygltf::Texture t;
    t.source = 0;
    t.sampler = 0;
    m.textures.push_back(t);
    tinygltf::Sampler s;
    s.wrapS = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST;
    m.samplers.push_back(s);
    const Sampler got = gltf::textureSampler(m, 0, "f.gltf");
    EXPECT_EQ(got.wrapS, Sampler::Wrap::ClampToEdge);
    EXPECT_EQ(got.wrapT, Sampler::Wrap::Repeat);
    EXPECT_TRUE(got.mipmaps);
    EXPECT_EQ(got.mip, Sampler::Filter::Nearest);
    m.samplers[0].magFilter = 9984;
    EXPECT_EQ(refusal([&] { gltf::textureSampler(m, 0, "f.gltf"); }),
              "f.gltf: samplers[0].magFilter 9984 is not 9728 (NEAREST) or 9729 (LINEAR)");
    EXPECT_EQ(refusal([&] { gltf::textureImage(m, 3, "f.gltf", "materials[0].normalTexture"); }),
              "f.gltf: materials[0].normalTexture: texture 3 does not exist");
}

TEST(GltfMaterials, FactorsAreClampedAndColourImagesMarkedSrgb) {
    tinygltf::Model m;
    m.images.emplace_back();
    m.textures.emplace_back();
    m.textures[0].source = 0;
    tinygltf::Material mat;
    mat.pbrMetallicRoughness.baseColorFactor = {2.0, -1.0, std::nan(""), 0.5};
    mat.pbrMetallicRoughness.baseColorTexture.index = 0;
    mat.emissiveFactor = {0.5, 0.5, 0.5};
    m.materials.push_back(mat);
    std::vector<Image> images(1);
    const Material out = gltf::loadMaterial(m, 0, "f.gltf", images);
    EXPECT_EQ(out.baseColor, glm::vec4(1.0f, 0.0f, 1.0f, 0.5f));  // NaN: the glTF default (1)
    EXPECT_EQ(out.albedoImage, 0);
    EXPECT_TRUE(images[0].srgb);
    EXPECT_EQ(out.emissive, glm::vec3(0.5f));
    EXPECT_TRUE(out.perceptualRoughness);  // a glTF material, not one of Bodhi's own
}

// ---- NodeTree --------------------------------------------------------------------------------

TEST(GltfNodeTree, InstancesCarryTheirWorldTransformAndCyclesAreRefused) {
    tinygltf::Model m;
    m.nodes.resize(2);
    m.nodes[0].translation = {1, 0, 0};
    m.nodes[0].children = {1};
    m.nodes[1].translation = {0, 2, 0};
    m.scenes.emplace_back();
    m.scenes[0].nodes = {0};
    const auto inst = gltf::expandNodes(m, "f.gltf", {});
    ASSERT_EQ(inst.size(), 2u);
    EXPECT_EQ(glm::dvec3(inst[1].world[3]), glm::dvec3(1, 2, 0));
    m.nodes[1].children = {0};
    EXPECT_EQ(refusal([&] { gltf::expandNodes(m, "f.gltf", {}); }),
              "f.gltf: nodes[0] is its own ancestor (the node graph has a cycle)");
}

TEST(GltfNodeTree, TheInstanceBudgetIsSpentBeforeTheTreeExpands) {
    tinygltf::Model m;
    m.nodes.resize(3);
    m.nodes[0].children = {1, 1, 1};  // one node instanced three times
    bodhi::core::SceneLimits limits;
    limits.nodeInstances = 3;
    EXPECT_EQ(refusal([&] { gltf::expandNodes(m, "f.gltf", limits); }),
              "f.gltf: expanding the node tree reaches nodes[1] as instance 4, over the limit of 3 "
              "(raise it with --max-node-instances)");
}

// ---- Placement -------------------------------------------------------------------------------

TEST(GltfPlacement, AMirroringInstanceFlipsTheWindingAndAFarSceneIsRecentred) {
    auto m = modelWith(bytesOf<float>({0, 0, 0, 1, 0, 0, 0, 1, 0}));
    tinygltf::Primitive prim;
    prim.attributes["POSITION"] =
        addAccessor(m, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, 3);
    m.meshes.emplace_back();
    m.meshes[0].primitives.push_back(prim);
    m.nodes.resize(1);
    m.nodes[0].mesh = 0;
    gltf::AccessorReader rd{m, "f.gltf", false, 100};
    gltf::DecodedMeshes meshes(rd, 0);
    const glm::dmat4 far = glm::translate(glm::dmat4(1.0), glm::dvec3(1e5, 0, 0));
    std::vector<gltf::Instance> inst = {{0, glm::scale(far, glm::dvec3(-1, 1, 1))}};
    Scene scene;
    scene.origin = gltf::drawnOrigin("f.gltf", m, inst, meshes);
    EXPECT_EQ(scene.origin, glm::dvec3(1e5 - 0.5, 0.5, 0));
    gltf::placeInstances(m, inst, meshes, scene);
    ASSERT_EQ(scene.vertices.size(), 3u);  // no NORMAL: flat, one vertex per corner
    const glm::vec3 a = scene.vertices[scene.indices[0]].position,
                    b = scene.vertices[scene.indices[1]].position,
                    c = scene.vertices[scene.indices[2]].position;
    // The file's triangle faces +z; mirrored in x and rewound, it still faces +z.
    EXPECT_GT(glm::cross(b - a, c - a).z, 0.0f);
    EXPECT_EQ(scene.vertices[0].normal, glm::vec3(0, 0, 1));
}
