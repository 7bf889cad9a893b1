// Pre-flight checks on a glTF file's raw JSON (Preflight.h).
#include "renderer/scene/gltf/Preflight.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <map>
#include <set>

#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

// Extensions a file may require: Bodhi reads them (KHR_mesh_quantization: integer attributes;
// KHR_texture_transform; KHR_materials_emissive_strength).
const std::set<std::string> kSupportedRequired = {"KHR_mesh_quantization", "KHR_texture_transform",
                                                  "KHR_materials_emissive_strength"};
const std::set<std::string> kCompression = {"KHR_draco_mesh_compression", "EXT_meshopt_compression",
                                            "KHR_meshopt_compression"};

// Expected JSON type of a property, by name. A name used with two types in the schema (node
// "scale" is an array, normalTexture "scale" a number) accepts either.
enum Kind : unsigned { kUint = 1, kNumber = 2, kString = 4, kBool = 8, kObject = 16, kArray = 32 };
const std::map<std::string, unsigned> kKinds = {{"scene", kUint},
                                                {"buffer", kUint},
                                                {"bufferView", kUint},
                                                {"byteOffset", kUint},
                                                {"byteLength", kUint},
                                                {"byteStride", kUint},
                                                {"count", kUint},
                                                {"componentType", kUint},
                                                {"target", kUint | kObject},
                                                {"mesh", kUint},
                                                {"material", kUint},
                                                {"indices", kUint | kObject},
                                                {"mode", kUint},
                                                {"source", kUint},
                                                {"sampler", kUint},
                                                {"skin", kUint},
                                                {"camera", kUint},
                                                {"index", kUint},
                                                {"texCoord", kUint},
                                                {"node", kUint},
                                                {"input", kUint},
                                                {"output", kUint},
                                                {"magFilter", kUint},
                                                {"minFilter", kUint},
                                                {"wrapS", kUint},
                                                {"wrapT", kUint},
                                                {"inverseBindMatrices", kUint},
                                                {"skeleton", kUint},
                                                {"name", kString},
                                                {"uri", kString},
                                                {"mimeType", kString},
                                                {"type", kString},
                                                {"alphaMode", kString},
                                                {"version", kString},
                                                {"generator", kString},
                                                {"metallicFactor", kNumber},
                                                {"roughnessFactor", kNumber},
                                                {"alphaCutoff", kNumber},
                                                {"strength", kNumber},
                                                {"emissiveStrength", kNumber},
                                                {"scale", kNumber | kArray},
                                                {"rotation", kNumber | kArray},
                                                {"doubleSided", kBool},
                                                {"normalized", kBool},
                                                {"translation", kArray},
                                                {"matrix", kArray},
                                                {"baseColorFactor", kArray},
                                                {"emissiveFactor", kArray},
                                                {"offset", kArray},
                                                {"min", kArray},
                                                {"max", kArray},
                                                {"nodes", kArray},
                                                {"children", kArray},
                                                {"primitives", kArray},
                                                {"attributes", kObject},
                                                {"extensionsUsed", kArray},
                                                {"extensionsRequired", kArray},
                                                {"asset", kObject},
                                                {"pbrMetallicRoughness", kObject},
                                                {"normalTexture", kObject},
                                                {"occlusionTexture", kObject},
                                                {"emissiveTexture", kObject},
                                                {"baseColorTexture", kObject},
                                                {"metallicRoughnessTexture", kObject},
                                                {"sparse", kObject},
                                                {"values", kObject},
                                                {"extensions", kObject},
                                                {"accessors", kArray},
                                                {"bufferViews", kArray},
                                                {"buffers", kArray},
                                                {"meshes", kArray},
                                                {"materials", kArray},
                                                {"textures", kArray},
                                                {"images", kArray},
                                                {"samplers", kArray},
                                                {"scenes", kArray},
                                                {"skins", kArray},
                                                {"cameras", kArray},
                                                {"animations", kArray}};

unsigned kindOf(const std::string& key) {
    auto it = kKinds.find(key);
    return it == kKinds.end() ? 0u : it->second;
}

const char* typeName(const json& v) {
    if (v.is_number_unsigned() || v.is_number_integer()) return "an integer";
    if (v.is_number()) return "a number";
    if (v.is_string()) return "a string";
    if (v.is_boolean()) return "a boolean";
    if (v.is_object()) return "an object";
    if (v.is_array()) return "an array";
    return "null";
}

std::string expected(unsigned kind) {
    std::string s;
    auto add = [&](unsigned bit, const char* n) {
        if (kind & bit) s += (s.empty() ? "" : " or ") + std::string(n);
    };
    add(kUint, "a non-negative integer");
    add(kNumber, "a number");
    add(kString, "a string");
    add(kBool, "a boolean");
    add(kObject, "an object");
    add(kArray, "an array");
    return s;
}

bool matches(const json& v, unsigned kind) {
    if ((kind & kUint) && v.is_number_integer() &&
        !(v.is_number_integer() && v.get<std::int64_t>() < 0))
        return true;
    if ((kind & kNumber) && v.is_number()) return true;
    if ((kind & kString) && v.is_string()) return true;
    if ((kind & kBool) && v.is_boolean()) return true;
    if ((kind & kObject) && v.is_object()) return true;
    if ((kind & kArray) && v.is_array()) return true;
    return false;
}

}  // namespace

// Checks the types of the properties the loader reads, anywhere in the tree ("extras" is free).
void checkTypes(const json& v, const std::string& where, const std::string& path, int depth) {
    if (depth > 64) fail(path, where + ": JSON nested deeper than 64");
    if (v.is_array()) {
        for (std::size_t i = 0; i < v.size(); ++i)
            checkTypes(v[i], where + "[" + std::to_string(i) + "]", path, depth + 1);
        return;
    }
    if (!v.is_object()) return;
    for (auto it = v.begin(); it != v.end(); ++it) {
        const std::string& key = it.key();
        if (key == "extras") continue;
        if (where.empty() && !kindOf(key)) continue;  // top-level data of some extension
        std::string at = where.empty() ? key : where + "." + key;
        unsigned kind = kindOf(key);
        if (where.size() >= 10 && where.compare(where.size() - 10, 10, "attributes") == 0)
            kind = kUint;  // attribute name -> accessor index
        if (kind && !matches(it.value(), kind))
            fail(path, at + ": expected " + expected(kind) + ", got " +
                           (it.value().is_number() ? it.value().dump() : typeName(it.value())));
        if (key == "extensions") {
            // Only the extensions Bodhi reads are checked: others have their own schemas.
            for (auto e = it.value().begin(); e != it.value().end(); ++e) {
                if (!e.value().is_object())
                    fail(path,
                         at + "." + e.key() + ": expected an object, got " + typeName(e.value()));
                if (kSupportedRequired.count(e.key()))
                    checkTypes(e.value(), at + "." + e.key(), path, depth + 1);
            }
            continue;
        }
        checkTypes(it.value(), at, path, depth + 1);
    }
}

// The JSON of a .gltf, or the JSON chunk of a .glb (header checked).
std::string jsonText(const std::string& path, const std::vector<char>& bytes, bool binary) {
    if (!binary) return std::string(bytes.begin(), bytes.end());
    auto u32 = [&](std::size_t at) {
        std::uint32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    };
    if (bytes.size() < 20 || std::memcmp(bytes.data(), "glTF", 4) != 0)
        fail(path, "not a loadable glTF 2.0 file: no glTF binary header");
    if (u32(4) != 2)
        fail(path, "not a loadable glTF 2.0 file: glTF binary version " + std::to_string(u32(4)));
    std::uint64_t jsonLen = u32(12);
    if (u32(16) != 0x4E4F534Au || 20 + jsonLen > bytes.size())
        fail(path, "not a loadable glTF 2.0 file: the JSON chunk is missing or truncated");
    return std::string(bytes.data() + 20, bytes.data() + 20 + jsonLen);
}

std::string uriDecode(const std::string& s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() &&
            std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += s[i];
        }
    }
    return out;
}

bool insideFolder(const fs::path& root, const fs::path& p) {
    std::error_code ec;
    fs::path c = fs::weakly_canonical(p, ec);
    if (ec) return false;
    auto rel = c.lexically_relative(root);
    return !rel.empty() && *rel.begin() != "..";
}

namespace {

// Bytes a buffer really holds (not what it declares): the GLB's BIN chunk, a data: URI's payload
// or the file beside the scene. -1: unknown here (tinygltf then checks it).
std::int64_t bufferBytes(const json& b, std::size_t index, const std::vector<char>* glb,
                         const fs::path& root) {
    if (!b.contains("uri")) {
        if (index != 0 || !glb || glb->size() < 20) return 0;
        std::uint32_t jsonLen = 0, binLen = 0;
        std::memcpy(&jsonLen, glb->data() + 12, 4);
        std::uint64_t at = 20 + std::uint64_t(jsonLen);
        if (at + 8 > glb->size()) return 0;
        std::memcpy(&binLen, glb->data() + at, 4);
        return std::int64_t(std::min<std::uint64_t>(binLen, glb->size() - at - 8));
    }
    const std::string uri = b["uri"];
    if (uri.rfind("data:", 0) == 0) {
        std::size_t comma = uri.find(',');
        return comma == std::string::npos ? 0 : std::int64_t((uri.size() - comma - 1) / 4 * 3);
    }
    std::error_code ec;
    auto n = fs::file_size(root / fs::path(uriDecode(uri)), ec);
    return ec ? -1 : std::int64_t(n);
}

}  // namespace

void checkImageViews(const std::string& path, const json& j, const std::vector<char>* glb,
                     const fs::path& root) {
    if (!j.contains("images")) return;
    const json empty = json::array();
    const json& views = j.contains("bufferViews") ? j["bufferViews"] : empty;
    const json& buffers = j.contains("buffers") ? j["buffers"] : empty;
    for (std::size_t i = 0; i < j["images"].size(); ++i) {
        const auto& img = j["images"][i];
        if (!img.is_object() || !img.contains("bufferView")) continue;
        const std::string el = "images[" + std::to_string(i) + "]";
        const auto bvIndex = img["bufferView"].get<std::int64_t>();
        if (bvIndex < 0 || bvIndex >= std::int64_t(views.size()))
            fail(path, el + " names a missing bufferView");
        const auto& bv = views[std::size_t(bvIndex)];
        const std::string bvName = "bufferViews[" + std::to_string(bvIndex) + "]";
        const auto bIndex = bv.value("buffer", std::int64_t(-1));
        if (bIndex < 0 || bIndex >= std::int64_t(buffers.size()))
            fail(path, bvName + " names a missing buffer");
        const std::uint64_t off = bv.value("byteOffset", std::uint64_t(0));
        const std::uint64_t len = bv.value("byteLength", std::uint64_t(0));
        const auto& buf = buffers[std::size_t(bIndex)];
        std::uint64_t end = 0;
        const std::uint64_t declared = buf.value("byteLength", std::uint64_t(0));
        const std::int64_t held = bufferBytes(buf, std::size_t(bIndex), glb, root);
        if (__builtin_add_overflow(off, len, &end) || end > declared ||
            (held >= 0 && end > std::uint64_t(held)))
            fail(path, el + " lies in " + bvName + " (offset " + std::to_string(off) + ", " +
                           std::to_string(len) + " bytes), past the end of buffers[" +
                           std::to_string(bIndex) + "] (" +
                           std::to_string(
                               held >= 0 ? std::min<std::uint64_t>(declared, std::uint64_t(held))
                                         : declared) +
                           " bytes)");
    }
}

namespace {

// Required extensions first: a file for another renderer is refused by what it needs.
void checkRequired(const std::string& path, const json& j) {
    if (j.contains("extensionsRequired") && !j["extensionsRequired"].is_array())
        fail(path, "extensionsRequired: expected an array");
    if (!j.contains("extensionsRequired")) return;
    for (std::size_t i = 0; i < j["extensionsRequired"].size(); ++i) {
        const auto& e = j["extensionsRequired"][i];
        if (!e.is_string())
            fail(path, "extensionsRequired[" + std::to_string(i) + "]: expected a string");
        std::string name = e;
        if (kCompression.count(name))
            fail(path, "extensionsRequired names " + name +
                           " (compressed meshes), which Bodhi does not decode: re-export "
                           "uncompressed");
        if (!kSupportedRequired.count(name))
            fail(path, "extensionsRequired names " + name + ", which Bodhi does not implement");
    }
}

void checkVersion(const std::string& path, const json& j) {
    if (!j.contains("asset") || !j["asset"].contains("version"))
        fail(path, "asset.version is missing (required by glTF 2.0)");
    const std::string version = j["asset"]["version"];
    if (version.rfind("2.", 0) != 0)
        fail(path, "asset.version is '" + version + "'; Bodhi reads glTF 2.x");
}

// A compressed primitive in a file that merely uses (not requires) the extension.
void checkUncompressed(const std::string& path, const json& j) {
    if (!j.contains("meshes")) return;
    for (std::size_t m = 0; m < j["meshes"].size(); ++m) {
        const auto& mesh = j["meshes"][m];
        if (!mesh.is_object() || !mesh.contains("primitives")) continue;
        for (std::size_t p = 0; p < mesh["primitives"].size(); ++p) {
            const auto& prim = mesh["primitives"][p];
            if (!prim.is_object() || !prim.contains("extensions")) continue;
            for (const auto& name : kCompression)
                if (prim["extensions"].contains(name))
                    fail(path, "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) +
                                   "] is compressed with " + name +
                                   ", which Bodhi does not decode: re-export uncompressed");
        }
    }
}

// Bytes of the files beside the scene its buffers and images name; each must be a regular file
// inside the scene's folder.
std::uint64_t externalBytes(const std::string& path, const json& j, const fs::path& root) {
    std::uint64_t external = 0;
    for (const char* kind : {"buffers", "images"}) {
        if (!j.contains(kind)) continue;
        for (std::size_t i = 0; i < j[kind].size(); ++i) {
            const auto& b = j[kind][i];
            if (!b.is_object() || !b.contains("uri")) continue;
            std::string uri = b["uri"];
            if (uri.rfind("data:", 0) == 0) continue;
            std::string el = std::string(kind) + "[" + std::to_string(i) + "].uri '" + uri + "'";
            fs::path rel = fs::path(uriDecode(uri));
            if (rel.is_absolute() || uri.find("://") != std::string::npos ||
                !insideFolder(root, root / rel))
                fail(path,
                     el + " is outside the scene folder (only files beside the scene are read)");
            std::error_code ec;
            if (!fs::is_regular_file(root / rel, ec))
                fail(path, el + " is missing (no such file beside the scene)");
            external += fs::file_size(root / rel, ec);
        }
    }
    return external;
}

}  // namespace

std::uint64_t preflight(const std::string& path, const json& j, const fs::path& root) {
    if (!j.is_object()) fail(path, "not a loadable glTF 2.0 file: the top level is not an object");
    checkRequired(path, j);
    checkTypes(j, "", path, 0);
    checkVersion(path, j);
    checkUncompressed(path, j);
    return externalBytes(path, j, root);
}

}  // namespace bodhi::scene::gltf
