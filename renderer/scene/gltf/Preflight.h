#pragma once
// Stage 1 of loading a glTF file: checks on the raw JSON (nlohmann), before tinygltf sees it, so
// that what Bodhi refuses is refused by name and tinygltf never reads what it should not: schema
// types of the properties the loader reads, extensionsRequired (Draco and meshopt by name),
// asset.version, external files (missing, outside the scene's folder), and image bufferViews
// against the bytes their buffers really hold. Each check throws SceneError (Refusal.h).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace bodhi::scene::gltf {

/// The JSON text of a .gltf (`binary` false: all of `bytes`), or the JSON chunk of a .glb, whose
/// header is checked (magic, version 2, a whole JSON chunk).
std::string jsonText(const std::string& path, const std::vector<char>& bytes, bool binary);

/// Refuses a property of the wrong JSON type anywhere in the tree, by property name ("extras" and
/// unknown top-level keys are free; inside "extensions" only the extensions Bodhi reads).
void checkTypes(const nlohmann::json& v, const std::string& where, const std::string& path,
                int depth);

/// The whole pre-flight on document `j` of the scene at `path` in folder `root`; returns the
/// bytes of the external files (buffers, images) it names, all of which exist beside the scene.
std::uint64_t preflight(const std::string& path, const nlohmann::json& j,
                        const std::filesystem::path& root);

/// Refuses an image stored in a bufferView whose range lies past what its buffer holds (the GLB's
/// BIN chunk in `glb`, a data: URI's payload or the file beside the scene). Image bufferViews reach
/// tinygltf's image decoder before any accessor check, so this runs first.
void checkImageViews(const std::string& path, const nlohmann::json& j, const std::vector<char>* glb,
                     const std::filesystem::path& root);

/// `%XX` escapes of a URI decoded (others kept as they are).
std::string uriDecode(const std::string& s);

/// Whether `p`, resolved through the file system, lies inside folder `root` (canonical).
bool insideFolder(const std::filesystem::path& root, const std::filesystem::path& p);

}  // namespace bodhi::scene::gltf
