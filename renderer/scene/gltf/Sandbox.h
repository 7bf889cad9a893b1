#pragma once
// Stage 2 of loading a glTF file: tinygltf parses it with file access sandboxed to the scene's
// folder (no writes, nothing outside it) and an image loader that reads each image's size from its
// header and refuses it against SceneLimits before any pixel is decoded.
#include <filesystem>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "core/SceneLimits.h"

namespace bodhi::scene::gltf {

/// The model in `bytes` (the whole file at `path`; `binary`: a .glb) whose external files lie in
/// `root`. Throws SceneError with the first refusal or tinygltf's error, on one line.
tinygltf::Model parseSandboxed(const std::string& path, const std::vector<char>& bytes, bool binary,
                               const std::filesystem::path& root,
                               const core::SceneLimits& limits);

}  // namespace bodhi::scene::gltf
