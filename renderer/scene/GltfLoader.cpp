// glTF 2.0 -> scene::Scene through tinygltf. The file is untrusted: every number read from it is
// checked before use, every size is computed with overflow checks, and every cost (bytes, images,
// node instances, triangles) is bounded by SceneLimits *before* it is paid. The stages, one file
// each under gltf/:
//   1. Preflight: checks on the raw JSON (nlohmann): schema types, extensionsRequired, Draco,
//      external files (missing / outside the folder / too big), so tinygltf never sees what we
//      refuse;
//   2. Sandbox: tinygltf parses, with sandboxed file access and an image loader that reads the
//      header's size before decoding; Materials turns its images and materials into ours;
//   3. NodeTree: the node tree is expanded with an instance budget and triangles are counted from
//      accessor counts; only then are accessors decoded (Accessors, Primitives: once per mesh)
//      and the instances placed (Placement).
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "renderer/scene/Scene.h"
#include "renderer/scene/gltf/Accessors.h"
#include "renderer/scene/gltf/Materials.h"
#include "renderer/scene/gltf/NodeTree.h"
#include "renderer/scene/gltf/Placement.h"
#include "renderer/scene/gltf/Preflight.h"
#include "renderer/scene/gltf/Primitives.h"
#include "renderer/scene/gltf/Refusal.h"
#include "renderer/scene/gltf/Sandbox.h"

namespace bodhi::scene {
namespace fs = std::filesystem;
using gltf::fail;
using gltf::overLimit;
using nlohmann::json;
namespace {

// A file that passed stage 1: its bytes, folder, and whether it is a .glb or is quantized.
struct Checked {
    std::vector<char> bytes;
    fs::path root;
    bool binary = false;
    bool quantized = false;  // KHR_mesh_quantization is used
};

Checked readChecked(const std::string& path, const core::SceneLimits& limits) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail(path, "no such file");
    const std::uint64_t fileBytes = fs::file_size(path, ec);
    if (fileBytes > limits.fileBytes)
        overLimit(path, "the file is", fileBytes, limits.fileBytes,
                  &core::SceneLimits::fileBytes);
    Checked c;
    c.root = fs::weakly_canonical(fs::absolute(path)).parent_path();
    c.binary = fs::path(path).extension() == ".glb";
    c.bytes.resize(fileBytes);
    {
        std::ifstream in(path, std::ios::binary);
        if (!in.read(c.bytes.data(), std::streamsize(fileBytes))) fail(path, "cannot be read");
    }
    json j;
    try {
        j = json::parse(gltf::jsonText(path, c.bytes, c.binary));
    } catch (const json::exception& e) {
        fail(path, std::string("not a loadable glTF 2.0 file: ") + e.what());
    }
    std::uint64_t external = 0;
    try {
        external = gltf::preflight(path, j, c.root);
        gltf::checkImageViews(path, j, c.binary ? &c.bytes : nullptr, c.root);
    } catch (const json::exception& e) {  // a shape checkTypes does not cover
        fail(path, std::string("not a loadable glTF 2.0 file: ") + e.what());
    }
    if (fileBytes + external > limits.fileBytes)
        overLimit(path, "the file and the buffers and images it names are", fileBytes + external,
                  limits.fileBytes, &core::SceneLimits::fileBytes);
    if (j.contains("extensionsUsed"))
        for (const auto& e : j["extensionsUsed"])
            if (e == "KHR_mesh_quantization") c.quantized = true;
    return c;
}

}  // namespace

Scene loadGltf(const std::string& path, const core::SceneLimits& limits) {
    Checked checked = readChecked(path, limits);
    const tinygltf::Model model =
        gltf::parseSandboxed(path, checked.bytes, checked.binary, checked.root, limits);
    checked.bytes = {};

    Scene scene;
    scene.sourcePath = path;
    scene.name = fs::path(path).stem().string();
    scene.images = gltf::loadImages(model, path);
    for (std::size_t i = 0; i < model.materials.size(); ++i)
        scene.materials.push_back(gltf::loadMaterial(model, i, path, scene.images));
    const int defaultMaterial = static_cast<int>(scene.materials.size());
    scene.materials.push_back(Material{});  // for primitives without a material

    const std::vector<gltf::Instance> instances = gltf::expandNodes(model, path, limits);
    // Each mesh is decoded once, on first use. More elements than three per allowed triangle, or
    // than a uint32 index can reach, is refused.
    const gltf::AccessorReader rd{model, path, checked.quantized,
                                  std::min<std::uint64_t>(3 * limits.triangles + 3, 1ull << 32)};
    gltf::DecodedMeshes meshes(rd, defaultMaterial);
    scene.origin = gltf::drawnOrigin(path, model, instances, meshes);
    gltf::placeInstances(model, instances, meshes, scene);
    if (scene.indices.empty()) fail(path, "contains no triangles (every primitive is empty)");
    return scene;
}

}  // namespace bodhi::scene
