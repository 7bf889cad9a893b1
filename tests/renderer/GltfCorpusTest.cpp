// Every glTF 2.0 file of Debian's assimp-testmodels (valid and deliberately broken ones) either
// renders a sane frame (not flat, every value finite) or is refused with the message the table
// below expects. A file in the folder missing from the table fails the test, so the table stays
// the whole story. Frames are 64x48 so llvmpipe keeps the whole corpus to seconds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "renderer/scene/Scene.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
namespace fs = std::filesystem;

namespace {

const fs::path kCorpus = "/usr/share/assimp/models/glTF2";

// File (relative to kCorpus) -> "" when it must render, else a fragment of its refusal.
const std::map<std::string, std::string> kExpected = {
    {"2CylinderEngine-glTF-Binary/2CylinderEngine.glb", ""},
    {"BoxBadNormals-glTF-Binary/BoxBadNormals.glb", ""},
    {"BoxTexcoords-glTF/boxTexcoords.gltf", ""},
    {"BoxTextured-glTF-Binary/BoxTextured.glb", ""},
    {"BoxTextured-glTF-Embedded/BoxTextured.gltf", ""},
    {"BoxTextured-glTF-pbrSpecularGlossiness/BoxTextured.gltf", ""},
    {"BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf",
     "extensionsRequired names KHR_technique_webgl"},
    {"BoxTextured-glTF/BoxTextured.gltf", ""},
    {"BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "vertex 0 has a non-finite position"},
    {"ClearCoat-glTF/ClearCoatTest.gltf", ""},
    {"IncorrectVertexArrays/Cube.gltf", "35 indices are not a whole number of triangles"},
    {"IndexOutOfRange/AllIndicesOutOfRange.gltf", "index 65535 (at 0) is out of range"},
    {"IndexOutOfRange/IndexOutOfRange.gltf", "index 255 (at 0) is out of range"},
    {"MissingBin/BoxTextured.gltf", "buffers[0].uri 'BoxTextured0.bin' is missing"},
    {"RecursiveNodes/RecursiveNodes.gltf", "nodes[0] is its own ancestor"},
    {"SchemaFailures/sceneWrongType.gltf", "scene: expected a non-negative integer, got a string"},
    {"TestNoRootNode/NoScene.gltf", "contains no triangles"},
    {"TestNoRootNode/SceneWithoutNodes.gltf", "contains no triangles"},
    {"cameras/Cameras.gltf", ""},
    {"draco/2CylinderEngine.gltf", "KHR_draco_mesh_compression"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_00.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_01.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_02.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_03.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_04.gltf", ""},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_05.gltf", ""},  // strip
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_06.gltf", ""},  // fan
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_07.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_08.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_09.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_10.gltf", "only points or lines"},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_11.gltf", ""},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_12.gltf", ""},
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_13.gltf", ""},  // indexed strip
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_14.gltf", ""},  // indexed fan
    {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_15.gltf", ""},
    {"glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf", ""},
    {"issue_3269/texcoord_crash.gltf", ""},
    {"simple_skin/simple_skin.gltf", ""},
    {"textureTransform/TextureTransformTest.gltf", ""},
    {"wrongTypes/badArray.gltf", "meshes[0].primitives: expected an array"},
    {"wrongTypes/badExtension.gltf", "KHR_texture_transform: expected an object"},
    {"wrongTypes/badNumber.gltf", "normalTexture.scale: expected a number"},
    {"wrongTypes/badObject.gltf", "pbrMetallicRoughness: expected an object"},
    {"wrongTypes/badString.gltf", "scenes[0].name: expected a string"},
    {"wrongTypes/badUint.gltf", "baseColorTexture.index: expected a non-negative integer, got -1"},
};

std::vector<std::string> corpusFiles() {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(kCorpus))
        if (e.path().extension() == ".gltf" || e.path().extension() == ".glb")
            out.push_back(e.path().lexically_relative(kCorpus).string());
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace

TEST(GltfCorpus, EveryAssimpModelRendersOrIsRefusedWithItsExpectedMessage) {
    if (!fs::is_directory(kCorpus))
        GTEST_SKIP() << kCorpus << " missing (apt-get install assimp-testmodels)";
    auto dir = test::tempDir("corpus");
    auto renderer = test::makeRenderer(dir, {test::quad(1, 0.0f, {-1, -1}, {1, 1})});
    std::vector<std::pair<std::string, std::string>> toRender;
    for (const auto& rel : corpusFiles()) {
        auto want = kExpected.find(rel);
        ASSERT_NE(want, kExpected.end()) << rel << " is in the corpus but not in the table";
        const std::string path = (kCorpus / rel).string();
        std::string err;
        try {
            scene::loadGltf(path);
        } catch (const scene::SceneError& e) {
            err = e.what();
        }
        if (want->second.empty()) {
            EXPECT_EQ(err, "") << rel << " should load";
            if (err.empty()) toRender.emplace_back(rel, path);
        } else {
            EXPECT_NE(err.find(want->second), std::string::npos)
                << rel << ": expected '" << want->second << "', got '" << err << "'";
            EXPECT_EQ(err.rfind(path, 0), 0u) << "the message names the file: " << err;
            EXPECT_EQ(err.find('\n'), std::string::npos) << "one line: " << err;
        }
    }
    for (std::size_t i = 0; i < toRender.size(); ++i)
        renderer.registerScene("corpus" + std::to_string(i), toRender[i].second);
    for (std::size_t i = 0; i < toRender.size(); ++i) {
        core::FrameDesc d;
        d.width = 64;
        d.height = 48;
        d.scene = "corpus" + std::to_string(i);
        d.stages = {core::Stage::Composite, core::Stage::Final};  // HDR floats, then 8-bit
        d.format = core::ImageFormat::Exr;
        d.quality.shadowMapSize = 256;
        d.pointLights.count = 0;
        auto f = renderer.render(d);
        ASSERT_TRUE(f.ok()) << toRender[i].first << ": " << f.error;
        bool finite = true;
        for (float v : test::stageOf(f, core::Stage::Composite).rgba32f)
            finite &= std::isfinite(v);
        const auto& s = test::stageOf(f, core::Stage::Final);
        float lo = 1e30f, hi = -1e30f;
        for (std::size_t k = 0; k < s.rgba32f.size(); ++k)
            if (k % 4 < 3) lo = std::min(lo, s.rgba32f[k]), hi = std::max(hi, s.rgba32f[k]);
        EXPECT_TRUE(finite) << toRender[i].first << " has a non-finite pixel";
        EXPECT_GT(hi - lo, 0.02f) << toRender[i].first << " rendered a flat image";
    }
}
