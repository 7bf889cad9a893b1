// glTF 2.0 -> scene::Scene through tinygltf. The file is untrusted: every number read from it is
// checked before use, every size is computed with overflow checks, and every cost (bytes, images,
// node instances, triangles) is bounded by SceneLimits *before* it is paid. Stages:
//   1. pre-flight on the raw JSON (nlohmann): schema types, extensionsRequired, Draco, external
//      files (missing / outside the folder / too big) -- so tinygltf never sees what we refuse;
//   2. tinygltf parses, with sandboxed file access and an image loader that reads the header's
//      size before decoding;
//   3. the node tree is expanded with an instance budget, triangles are counted from accessor
//      counts, and only then are accessors decoded (once per mesh) and instanced.
#include <tiny_gltf.h>

#include <stb/stb_image.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "renderer/scene/Scene.h"

namespace bodhi::scene {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

// Extensions a file may require: Bodhi reads them (KHR_mesh_quantization: integer attributes;
// KHR_texture_transform; KHR_materials_emissive_strength).
const std::set<std::string> kSupportedRequired = {"KHR_mesh_quantization", "KHR_texture_transform",
                                                  "KHR_materials_emissive_strength"};
const std::set<std::string> kCompression = {"KHR_draco_mesh_compression", "EXT_meshopt_compression",
                                            "KHR_meshopt_compression"};
constexpr int kMaxDepth = 256;  // node nesting; deeper is refused (recursion stays shallow)

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw SceneError(path + ": " + what);
}

std::string limitFlag(std::uint64_t protocol::SceneLimits::*member) {
    for (const auto& f : protocol::kSceneLimitFields)
        if (f.member == member) return std::string(f.flag);
    return {};
}

[[noreturn]] void overLimit(const std::string& path, const std::string& what, std::uint64_t value,
                            std::uint64_t limit, std::uint64_t protocol::SceneLimits::*member) {
    fail(path, what + " " + std::to_string(value) + ", over the limit of " + std::to_string(limit) +
                   " (raise it with " + limitFlag(member) + ")");
}

// ---- 1. pre-flight on the raw JSON -------------------------------------------------------------

// Expected JSON type of a property, by name. A name used with two types in the schema (node
// "scale" is an array, normalTexture "scale" a number) accepts either.
enum Kind : unsigned { kUint = 1, kNumber = 2, kString = 4, kBool = 8, kObject = 16, kArray = 32 };
unsigned kindOf(const std::string& key) {
    static const std::map<std::string, unsigned> k = {{"scene", kUint},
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
    auto it = k.find(key);
    return it == k.end() ? 0u : it->second;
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

// Checks what tinygltf would otherwise discover late or report misleadingly; returns the bytes of
// external files the scene will read.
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

// Images in a bufferView reach the image decoder inside tinygltf, before the accessor checks: their
// ranges are checked here against what the buffer really holds (a fuzzer found a PNG in a
// bufferView that claimed more bytes than its GLB chunk had: the decoder read past the end).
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
                           std::to_string(held >= 0 ? std::min<std::uint64_t>(declared, std::uint64_t(held)) : declared) +
                           " bytes)");
    }
}

std::uint64_t preflight(const std::string& path, const json& j, const fs::path& root) {
    if (!j.is_object()) fail(path, "not a loadable glTF 2.0 file: the top level is not an object");
    // Required extensions first: a file for another renderer is refused by what it needs.
    if (j.contains("extensionsRequired") && !j["extensionsRequired"].is_array())
        fail(path, "extensionsRequired: expected an array");
    if (j.contains("extensionsRequired"))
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
    checkTypes(j, "", path, 0);
    if (!j.contains("asset") || !j["asset"].contains("version"))
        fail(path, "asset.version is missing (required by glTF 2.0)");
    const std::string version = j["asset"]["version"];
    if (version.rfind("2.", 0) != 0)
        fail(path, "asset.version is '" + version + "'; Bodhi reads glTF 2.x");
    if (j.contains("meshes"))
        for (std::size_t m = 0; m < j["meshes"].size(); ++m) {
            const auto& mesh = j["meshes"][m];
            if (!mesh.is_object() || !mesh.contains("primitives")) continue;
            for (std::size_t p = 0; p < mesh["primitives"].size(); ++p) {
                const auto& prim = mesh["primitives"][p];
                if (!prim.is_object() || !prim.contains("extensions")) continue;
                for (const auto& name : kCompression)
                    if (prim["extensions"].contains(name))
                        fail(path, "meshes[" + std::to_string(m) + "].primitives[" +
                                       std::to_string(p) + "] is compressed with " + name +
                                       ", which Bodhi does not decode: re-export uncompressed");
            }
        }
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

// ---- 2. tinygltf with sandboxed files and bounded images ---------------------------------------

struct LoadContext {
    fs::path root;
    protocol::SceneLimits limits;
    std::string path;
    std::string refusal;  // first refusal raised inside a tinygltf callback
    std::uint64_t pixels = 0;
};

bool sandboxExists(const std::string& p, void* ud) {
    auto* s = static_cast<LoadContext*>(ud);
    std::error_code ec;
    return insideFolder(s->root, p) && fs::is_regular_file(p, ec);
}
std::string sandboxExpand(const std::string& p, void*) {
    return p;
}
bool sandboxRead(std::vector<unsigned char>* out, std::string* err, const std::string& p,
                 void* ud) {
    auto* s = static_cast<LoadContext*>(ud);
    if (!insideFolder(s->root, p)) {
        if (err) *err += "refused to read '" + p + "': outside the scene folder\n";
        return false;
    }
    return tinygltf::ReadWholeFile(out, err, p, nullptr);
}
bool sandboxWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is not allowed while loading\n";
    return false;
}

// Reads the image's dimensions from its header and refuses it before any pixel is decoded.
bool loadImage(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
               const unsigned char* bytes, int size, void* ud) {
    auto* c = static_cast<LoadContext*>(ud);
    const std::string el = "images[" + std::to_string(index) + "]";
    auto refuse = [&](const std::string& what) {
        if (c->refusal.empty()) c->refusal = what;
        if (err) *err += what + "\n";
        return false;
    };
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(bytes, size, &w, &h, &comp))
        return refuse(el + " is not a decodable PNG/JPEG: " + std::string(stbi_failure_reason()));
    const std::uint64_t px = std::uint64_t(w) * std::uint64_t(h);
    if (w <= 0 || h <= 0) return refuse(el + " has no pixels");
    if (px > c->limits.imagePixels)
        return refuse(el + " is " + std::to_string(w) + "x" + std::to_string(h) + " = " +
                      std::to_string(px) + " pixels, over the limit of " +
                      std::to_string(c->limits.imagePixels) + " (raise it with " +
                      limitFlag(&protocol::SceneLimits::imagePixels) + ")");
    c->pixels += px;
    if (c->pixels > c->limits.texturePixels)
        return refuse(el + " brings the images to " + std::to_string(c->pixels) +
                      " pixels, over the limit of " + std::to_string(c->limits.texturePixels) +
                      " (raise it with " + limitFlag(&protocol::SceneLimits::texturePixels) + ")");
    int dw = 0, dh = 0, dc = 0;
    stbi_uc* p = stbi_load_from_memory(bytes, size, &dw, &dh, &dc, 4);
    if (!p) return refuse(el + " does not decode: " + std::string(stbi_failure_reason()));
    image->width = dw;
    image->height = dh;
    image->component = 4;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image.assign(p, p + std::size_t(dw) * std::size_t(dh) * 4);
    stbi_image_free(p);
    return true;
}

// ---- 3. accessors, with checked arithmetic -----------------------------------------------------

struct Reader {
    const tinygltf::Model& m;
    const std::string& path;
    bool quantized;  // KHR_mesh_quantization: integer attributes may be unnormalised
    std::uint64_t maxElements;

    // Where the `count` elements of `elemSize` bytes, `stride` apart, start in bufferView `bvIndex`
    // plus `offset`; refuses any range past the view or its buffer, with overflow-checked sums.
    const unsigned char* range(const std::string& el, int bvIndex, std::uint64_t offset,
                               std::uint64_t count, std::uint64_t elemSize,
                               std::uint64_t* strideOut, bool allowStride) const {
        if (bvIndex < 0 || bvIndex >= int(m.bufferViews.size()))
            fail(path, el + ": bufferView " + std::to_string(bvIndex) + " does not exist");
        const auto& bv = m.bufferViews[bvIndex];
        const std::string bvName = "bufferViews[" + std::to_string(bvIndex) + "]";
        if (bv.buffer < 0 || bv.buffer >= int(m.buffers.size()))
            fail(path, bvName + ": buffer " + std::to_string(bv.buffer) + " does not exist");
        const auto& buf = m.buffers[bv.buffer].data;
        std::uint64_t viewEnd = 0;
        if (__builtin_add_overflow(std::uint64_t(bv.byteOffset), std::uint64_t(bv.byteLength),
                                   &viewEnd) ||
            viewEnd > buf.size())
            fail(path, bvName + " (offset " + std::to_string(bv.byteOffset) + ", length " +
                           std::to_string(bv.byteLength) + ") lies past the end of buffers[" +
                           std::to_string(bv.buffer) + "] (" + std::to_string(buf.size()) +
                           " bytes)");
        std::uint64_t stride = allowStride && bv.byteStride ? bv.byteStride : elemSize;
        if (allowStride && bv.byteStride && bv.byteStride < elemSize)
            fail(path, el + ": byteStride " + std::to_string(bv.byteStride) + " of " + bvName +
                           " is smaller than an element (" + std::to_string(elemSize) + " bytes)");
        *strideOut = stride;
        if (count == 0) return buf.data() + bv.byteOffset;
        std::uint64_t span = 0, end = 0;
        if (__builtin_mul_overflow(stride, count - 1, &span) ||
            __builtin_add_overflow(span, elemSize, &span) ||
            __builtin_add_overflow(span, offset, &end) || end > bv.byteLength)
            fail(path, el + ": " + std::to_string(count) + " elements of " +
                           std::to_string(elemSize) + " bytes, stride " + std::to_string(stride) +
                           ", from offset " + std::to_string(offset) + " read past the end of " +
                           bvName + " (" + std::to_string(bv.byteLength) + " bytes)");
        return buf.data() + bv.byteOffset + offset;
    }

    static double component(int type, bool normalized, const unsigned char* q) {
        switch (type) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: {
                float v;
                std::memcpy(&v, q, 4);
                return v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                return normalized ? *q / 255.0 : *q;
            case TINYGLTF_COMPONENT_TYPE_BYTE: {
                auto s = static_cast<signed char>(*q);
                return normalized ? std::max(s / 127.0, -1.0) : s;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                std::uint16_t s;
                std::memcpy(&s, q, 2);
                return normalized ? s / 65535.0 : s;
            }
            case TINYGLTF_COMPONENT_TYPE_SHORT: {
                std::int16_t s;
                std::memcpy(&s, q, 2);
                return normalized ? std::max(s / 32767.0, -1.0) : s;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
                std::uint32_t s;
                std::memcpy(&s, q, 4);
                return s;
            }
            default:
                return 0;
        }
    }

    const tinygltf::Accessor& accessor(int index, const std::string& user) const {
        if (index < 0 || index >= int(m.accessors.size()))
            fail(path, user + ": accessor " + std::to_string(index) + " does not exist");
        return m.accessors[index];
    }

    // Accessor `index` as `comps` values per element. `integers`: index data (unsigned integer
    // types only, never normalised). Otherwise integer types are normalised as glTF says, unless
    // KHR_mesh_quantization lets the accessor say otherwise.
    template <class T>
    std::vector<T> read(int index, int comps, bool integers, const std::string& user) const {
        const auto& acc = accessor(index, user);
        const std::string el = "accessors[" + std::to_string(index) + "]";
        const int n = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
        if (n != comps)
            fail(path, el + " (" + user + ") has " + std::to_string(n) +
                           " components per element, expected " + std::to_string(comps));
        const int ctype = acc.componentType;
        const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(ctype));
        if (integers ? (ctype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                        ctype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                        ctype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                     : (csize <= 0 || ctype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
                        ctype == TINYGLTF_COMPONENT_TYPE_DOUBLE))
            fail(path, el + " (" + user + ") has component type " + std::to_string(ctype) +
                           ", which glTF 2.0 does not allow there");
        const bool normalized =
            !integers && ctype != TINYGLTF_COMPONENT_TYPE_FLOAT && (acc.normalized || !quantized);
        const std::uint64_t elem = std::uint64_t(csize) * comps;
        // The range is checked before anything is allocated for it.
        std::uint64_t stride = 0;
        const unsigned char* base = acc.bufferView >= 0 ? range(el, acc.bufferView, acc.byteOffset,
                                                                acc.count, elem, &stride, true)
                                                        : nullptr;
        if (acc.count > maxElements)
            fail(path, el + " has " + std::to_string(acc.count) +
                           " elements, more than the triangle limit can use (" +
                           std::to_string(maxElements) + ")");
        std::vector<T> out(acc.count * comps, T(0));  // no bufferView: zeros (then sparse)
        auto store = [&](std::size_t i, const unsigned char* p) {
            for (int c = 0; c < comps; ++c) {
                double v = component(ctype, normalized, p + std::size_t(c) * csize);
                out[i * comps + c] = static_cast<T>(v);
            }
        };
        if (base) {
            for (std::size_t i = 0; i < acc.count; ++i) store(i, base + stride * i);
        }
        if (acc.sparse.isSparse) {
            const auto& sp = acc.sparse;
            const std::string sel = el + ".sparse";
            if (sp.count <= 0 || std::uint64_t(sp.count) > acc.count)
                fail(path, sel + ": count " + std::to_string(sp.count) + " is not in 1.." +
                               std::to_string(acc.count));
            const int itype = sp.indices.componentType;
            const int isize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(itype));
            if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                fail(path, sel + ".indices: component type " + std::to_string(itype) +
                               " is not an unsigned integer");
            if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0)
                fail(path, sel + ": negative byteOffset");
            std::uint64_t s1 = 0, s2 = 0;
            const unsigned char* ib =
                range(sel + ".indices", sp.indices.bufferView, std::uint64_t(sp.indices.byteOffset),
                      std::uint64_t(sp.count), std::uint64_t(isize), &s1, false);
            const unsigned char* vb =
                range(sel + ".values", sp.values.bufferView, std::uint64_t(sp.values.byteOffset),
                      std::uint64_t(sp.count), elem, &s2, false);
            double last = -1;
            for (int i = 0; i < sp.count; ++i) {
                double target = component(itype, false, ib + std::size_t(i) * isize);
                if (target >= double(acc.count) || target <= last)
                    fail(path, sel + ".indices[" + std::to_string(i) +
                                   "] = " + std::to_string(std::uint64_t(target)) +
                                   " is out of range or not increasing (" +
                                   std::to_string(acc.count) + " elements)");
                last = target;
                store(std::size_t(target), vb + std::size_t(i) * elem);
            }
        }
        return out;
    }
};

glm::dmat4 nodeMatrix(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) {
        glm::dmat4 m;
        for (int i = 0; i < 16; ++i) glm::value_ptr(m)[i] = n.matrix[i];
        return m;
    }
    glm::dmat4 m(1.0);
    if (n.translation.size() == 3)
        m = glm::translate(m, glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4)
        m *= glm::mat4_cast(
            glm::normalize(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2])));
    if (n.scale.size() == 3) m = glm::scale(m, glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
    return m;
}

bool finite(glm::dvec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// A primitive decoded once, in its mesh's local space, as a triangle list.
struct Decoded {
    std::vector<glm::vec3> pos, nrm;
    std::vector<glm::vec4> tan, col;
    std::vector<glm::vec2> uv;
    std::vector<std::uint32_t> idx;
    int material = 0;
};

bool isTriangles(int mode) {
    return mode == -1 || mode == TINYGLTF_MODE_TRIANGLES || mode == 5 || mode == 6;
}

// Triangles a primitive makes from `n` indices (or vertices) in `mode`.
/// a + b, or the largest value where that would wrap (a wrapped sum could pass a limit).
std::uint64_t saturatingAdd(std::uint64_t a, std::uint64_t b) {
    std::uint64_t sum = 0;
    return __builtin_add_overflow(a, b, &sum) ? ~std::uint64_t(0) : sum;
}

std::uint64_t trianglesOf(int mode, std::uint64_t n) {
    if (mode == 5 || mode == 6) return n >= 3 ? n - 2 : 0;
    return n / 3;
}

// Strips and fans as lists, winding kept (glTF 2.0 §3.7.2.1: strip triangle i is
// {i, i+1+i%2, i+2-i%2}; fan triangle i is {i+1, i+2, 0}).
std::vector<std::uint32_t> toList(int mode, const std::vector<std::uint32_t>& in) {
    if (mode != 5 && mode != 6) return in;
    std::vector<std::uint32_t> out;
    if (in.size() < 3) return out;
    out.reserve((in.size() - 2) * 3);
    for (std::size_t i = 0; i + 2 < in.size(); ++i) {
        if (mode == 5) {
            out.insert(out.end(), {in[i], in[i + 1 + i % 2], in[i + 2 - i % 2]});
        } else {
            out.insert(out.end(), {in[i + 1], in[i + 2], in[0]});
        }
    }
    return out;
}

int textureImage(const tinygltf::Model& m, int texture, const std::string& path,
                 const std::string& el) {
    if (texture < 0) return -1;
    if (texture >= int(m.textures.size()))
        fail(path, el + ": texture " + std::to_string(texture) + " does not exist");
    int src = m.textures[texture].source;
    if (src < 0 || src >= int(m.images.size()))
        fail(path, "textures[" + std::to_string(texture) + "]: image " + std::to_string(src) +
                       " does not exist");
    return src;
}

/// The sampler of texture `texture` (the default for none): glTF's numeric GL enums, any
/// other value refused.
Sampler textureSampler(const tinygltf::Model& m, int texture, const std::string& path) {
    Sampler out;
    if (texture < 0) return out;
    const int index = m.textures[texture].sampler;
    if (index < 0) return out;
    const std::string el = "samplers[" + std::to_string(index) + "]";
    if (index >= int(m.samplers.size()))
        fail(path, el + " (named by textures[" + std::to_string(texture) + "]) does not exist");
    const tinygltf::Sampler& smp = m.samplers[index];
    auto wrap = [&](int v, const char* field) {
        switch (v) {
            case TINYGLTF_TEXTURE_WRAP_REPEAT:
                return Sampler::Wrap::Repeat;
            case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
                return Sampler::Wrap::ClampToEdge;
            case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
                return Sampler::Wrap::MirroredRepeat;
        }
        fail(path, el + "." + field + " " + std::to_string(v) +
                       " is not 10497 (REPEAT), 33071 (CLAMP_TO_EDGE) or 33648 (MIRRORED_REPEAT)");
    };
    out.wrapS = wrap(smp.wrapS, "wrapS");
    out.wrapT = wrap(smp.wrapT, "wrapT");
    using F = Sampler::Filter;
    switch (smp.magFilter) {
        case -1:
            break;  // undefined: the default
        case TINYGLTF_TEXTURE_FILTER_NEAREST:
            out.mag = F::Nearest;
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR:
            out.mag = F::Linear;
            break;
        default:
            fail(path, el + ".magFilter " + std::to_string(smp.magFilter) +
                           " is not 9728 (NEAREST) or 9729 (LINEAR)");
    }
    auto minify = [&](F min, bool mipmaps, F mip) {
        out.min = min;
        out.mipmaps = mipmaps;
        out.mip = mip;
    };
    switch (smp.minFilter) {
        case -1:
            break;
        case TINYGLTF_TEXTURE_FILTER_NEAREST:
            minify(F::Nearest, false, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR:
            minify(F::Linear, false, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST:
            minify(F::Nearest, true, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST:
            minify(F::Linear, true, F::Nearest);
            break;
        case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR:
            minify(F::Nearest, true, F::Linear);
            break;
        case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR:
            minify(F::Linear, true, F::Linear);
            break;
        default:
            fail(path, el + ".minFilter " + std::to_string(smp.minFilter) +
                           " is not a glTF minification filter (9728, 9729, 9984-9987)");
    }
    return out;
}

double num(const tinygltf::Value& v, double fallback) {
    return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
}

UvTransform uvTransform(const tinygltf::ExtensionMap& ext, int texCoord) {
    UvTransform t;
    t.texCoord = texCoord;
    auto it = ext.find("KHR_texture_transform");
    if (it == ext.end() || !it->second.IsObject()) return t;
    const auto& v = it->second;
    auto vec2 = [&](const char* key, glm::vec2& out) {
        if (v.Has(key) && v.Get(key).IsArray() && v.Get(key).ArrayLen() == 2)
            out = glm::vec2(num(v.Get(key).Get(0), out.x), num(v.Get(key).Get(1), out.y));
    };
    vec2("offset", t.offset);
    vec2("scale", t.scale);
    if (v.Has("rotation")) t.rotation = static_cast<float>(num(v.Get("rotation"), 0));
    if (v.Has("texCoord")) t.texCoord = static_cast<int>(num(v.Get("texCoord"), texCoord));
    if (!std::isfinite(t.offset.x) || !std::isfinite(t.offset.y) || !std::isfinite(t.scale.x) ||
        !std::isfinite(t.scale.y) || !std::isfinite(t.rotation))
        t = UvTransform{};
    return t;
}

float clamp01(double v, double fallback) {
    return std::isfinite(v) ? float(std::clamp(v, 0.0, 1.0)) : float(fallback);
}

}  // namespace

glm::mat3 UvTransform::matrix() const {
    const float c = std::cos(rotation), s = std::sin(rotation);
    // Column-major: T * R * S, with the extension's rotation sign convention.
    glm::mat3 T(1, 0, 0, 0, 1, 0, offset.x, offset.y, 1);
    glm::mat3 R(c, -s, 0, s, c, 0, 0, 0, 1);
    glm::mat3 S(scale.x, 0, 0, 0, scale.y, 0, 0, 0, 1);
    return T * R * S;
}

Scene loadGltf(const std::string& path, const protocol::SceneLimits& limits) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail(path, "no such file");
    const std::uint64_t fileBytes = fs::file_size(path, ec);
    if (fileBytes > limits.fileBytes)
        overLimit(path, "the file is", fileBytes, limits.fileBytes,
                  &protocol::SceneLimits::fileBytes);
    const fs::path root = fs::weakly_canonical(fs::absolute(path)).parent_path();
    const bool binary = fs::path(path).extension() == ".glb";

    std::vector<char> bytes(fileBytes);
    {
        std::ifstream in(path, std::ios::binary);
        if (!in.read(bytes.data(), std::streamsize(fileBytes))) fail(path, "cannot be read");
    }
    json j;
    try {
        j = json::parse(jsonText(path, bytes, binary));
    } catch (const json::exception& e) {
        fail(path, std::string("not a loadable glTF 2.0 file: ") + e.what());
    }
    std::uint64_t external = 0;
    try {
        external = preflight(path, j, root);
        checkImageViews(path, j, binary ? &bytes : nullptr, root);
    } catch (const json::exception& e) {  // a shape checkTypes does not cover
        fail(path, std::string("not a loadable glTF 2.0 file: ") + e.what());
    }
    if (fileBytes + external > limits.fileBytes)
        overLimit(path, "the file and the buffers and images it names are", fileBytes + external,
                  limits.fileBytes, &protocol::SceneLimits::fileBytes);
    bool quantized = false;
    if (j.contains("extensionsUsed"))
        for (const auto& e : j["extensionsUsed"])
            if (e == "KHR_mesh_quantization") quantized = true;

    LoadContext ctx{root, limits, path, {}, 0};
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({sandboxExists, sandboxExpand, sandboxRead, sandboxWrite, &ctx});
    loader.SetImageLoader(loadImage, &ctx);
    tinygltf::Model model;
    std::string err, warn;
    const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
    bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(fileBytes),
                                                   root.string())
                     : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                                  unsigned(fileBytes), root.string());
    if (!ctx.refusal.empty()) fail(path, ctx.refusal);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        std::replace(err.begin(), err.end(), '\n', ' ');
        fail(path, "not a loadable glTF 2.0 file: " + (err.empty() ? warn : err));
    }
    bytes = {};

    Scene scene;
    scene.sourcePath = path;
    scene.name = fs::path(path).stem().string();

    for (std::size_t i = 0; i < model.images.size(); ++i) {
        const auto& img = model.images[i];
        const std::string el = "images[" + std::to_string(i) + "]";
        if (img.width <= 0 || img.height <= 0 || img.image.empty())
            fail(path, el + " ('" + img.name + img.uri + "') has no pixel data");
        if (img.bits != 8 || img.component != 4 ||
            img.image.size() != std::size_t(img.width) * std::size_t(img.height) * 4)
            fail(path, el + " has an unexpected pixel layout");
        scene.images.push_back({img.width, img.height, img.image, false});
    }

    for (std::size_t i = 0; i < model.materials.size(); ++i) {
        const auto& mat = model.materials[i];
        const std::string el = "materials[" + std::to_string(i) + "]";
        Material out;
        out.name = mat.name;
        const auto& pbr = mat.pbrMetallicRoughness;
        if (pbr.baseColorFactor.size() == 4) {
            glm::dvec4 c(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2],
                         pbr.baseColorFactor[3]);
            for (int k = 0; k < 4; ++k) out.baseColor[k] = clamp01(c[k], 1.0);
        } else {
            out.baseColor = glm::vec4(1.0f);
        }
        out.roughness = clamp01(pbr.roughnessFactor, 1.0);
        out.metallic = clamp01(pbr.metallicFactor, 1.0);
        out.albedoImage =
            textureImage(model, pbr.baseColorTexture.index, path, el + ".baseColorTexture");
        out.albedoUv = uvTransform(pbr.baseColorTexture.extensions, pbr.baseColorTexture.texCoord);
        out.albedoSampler = textureSampler(model, pbr.baseColorTexture.index, path);
        out.metallicRoughnessImage = textureImage(model, pbr.metallicRoughnessTexture.index, path,
                                                  el + ".metallicRoughnessTexture");
        out.metallicRoughnessUv = uvTransform(pbr.metallicRoughnessTexture.extensions,
                                              pbr.metallicRoughnessTexture.texCoord);
        out.metallicRoughnessSampler =
            textureSampler(model, pbr.metallicRoughnessTexture.index, path);
        out.normalImage = textureImage(model, mat.normalTexture.index, path, el + ".normalTexture");
        out.normalUv = uvTransform(mat.normalTexture.extensions, mat.normalTexture.texCoord);
        out.normalSampler = textureSampler(model, mat.normalTexture.index, path);
        out.normalScale =
            std::isfinite(mat.normalTexture.scale) ? float(mat.normalTexture.scale) : 1.0f;
        out.occlusionImage =
            textureImage(model, mat.occlusionTexture.index, path, el + ".occlusionTexture");
        out.occlusionUv =
            uvTransform(mat.occlusionTexture.extensions, mat.occlusionTexture.texCoord);
        out.occlusionSampler = textureSampler(model, mat.occlusionTexture.index, path);
        out.occlusionStrength = clamp01(mat.occlusionTexture.strength, 1.0);
        out.emissiveImage =
            textureImage(model, mat.emissiveTexture.index, path, el + ".emissiveTexture");
        out.emissiveUv = uvTransform(mat.emissiveTexture.extensions, mat.emissiveTexture.texCoord);
        out.emissiveSampler = textureSampler(model, mat.emissiveTexture.index, path);
        float strength = 1.0f;
        if (auto e = mat.extensions.find("KHR_materials_emissive_strength");
            e != mat.extensions.end() && e->second.Has("emissiveStrength"))
            strength = float(std::clamp(num(e->second.Get("emissiveStrength"), 1.0), 0.0, 1e4));
        if (mat.emissiveFactor.size() == 3)
            for (int k = 0; k < 3; ++k)
                out.emissive[k] =
                    std::isfinite(mat.emissiveFactor[k])
                        ? float(std::clamp(mat.emissiveFactor[k], 0.0, 1.0)) * strength
                        : 0.0f;
        if (mat.alphaMode == "MASK")
            out.alphaMode = AlphaMode::Mask;
        else if (mat.alphaMode == "BLEND")
            out.alphaMode = AlphaMode::Blend;
        else if (mat.alphaMode != "OPAQUE" && !mat.alphaMode.empty())
            fail(path, el + ".alphaMode '" + mat.alphaMode + "' is not OPAQUE, MASK or BLEND");
        out.alphaCutoff =
            std::isfinite(mat.alphaCutoff) ? float(std::max(mat.alphaCutoff, 0.0)) : 0.5f;
        out.doubleSided = mat.doubleSided;
        if (out.albedoImage >= 0) scene.images[out.albedoImage].srgb = true;
        if (out.emissiveImage >= 0) scene.images[out.emissiveImage].srgb = true;
        if (mat.extras.Has("bodhi_height_texture")) {
            const int tex = mat.extras.Get("bodhi_height_texture").GetNumberAsInt();
            out.heightImage = textureImage(model, tex, path, el + ".extras.bodhi_height_texture");
            out.heightSampler = textureSampler(model, tex, path);
        }
        if (mat.extras.Has("bodhi_uv_scale"))
            out.uvScale = static_cast<float>(num(mat.extras.Get("bodhi_uv_scale"), 1.0));
        if (mat.extras.Has("bodhi_height_to_roughness"))
            out.heightToRoughness =
                clamp01(num(mat.extras.Get("bodhi_height_to_roughness"), 0.0), 0.0);
        if (!std::isfinite(out.uvScale) || out.uvScale <= 0) out.uvScale = 1.0f;
        out.perceptualRoughness = !mat.extras.Has("bodhi_uv_scale");
        scene.materials.push_back(out);
    }
    const int defaultMaterial = static_cast<int>(scene.materials.size());
    scene.materials.push_back(Material{});  // for primitives without a material

    // Expand the node tree: every visit counts against the instance budget before it expands,
    // and triangles are counted from accessor counts before anything is decoded.
    struct Instance {
        int node;
        glm::dmat4 world;
    };
    std::vector<Instance> instances;
    struct Cost {
        std::uint64_t triangles = 0, vertices = 0;
    };
    std::vector<std::optional<Cost>> meshCost(model.meshes.size());
    // A count its bufferView cannot hold is a malformed file, not a big one: say so before the
    // counts reach the limits (whose message would ask for a limit no value satisfies).
    auto countFits = [&](int index) {
        const auto& acc = model.accessors[index];
        if (acc.bufferView < 0 || acc.bufferView >= int(model.bufferViews.size())) return;
        const int comps = tinygltf::GetNumComponentsInType(acc.type);
        const int componentBytes = tinygltf::GetComponentSizeInBytes(acc.componentType);
        if (comps <= 0 || componentBytes <= 0) return;  // refused with its reason when decoded
        const auto& bv = model.bufferViews[acc.bufferView];
        const std::uint64_t elem = std::uint64_t(comps) * std::uint64_t(componentBytes);
        const std::uint64_t stride = bv.byteStride ? bv.byteStride : elem;
        const std::uint64_t offset = acc.byteOffset;
        const std::uint64_t fits = bv.byteLength >= offset + elem && offset + elem >= offset
                                       ? (bv.byteLength - offset - elem) / stride + 1
                                       : 0;
        if (acc.count > fits)
            fail(path, "accessors[" + std::to_string(index) + "]: " + std::to_string(acc.count) +
                           " elements of " + std::to_string(elem) + " bytes, stride " +
                           std::to_string(stride) + ", from offset " + std::to_string(offset) +
                           " read past the end of bufferViews[" + std::to_string(acc.bufferView) +
                           "] (" + std::to_string(bv.byteLength) + " bytes)");
    };
    auto costOfMesh = [&](int meshIndex) -> Cost {
        auto& cached = meshCost[meshIndex];
        if (cached) return *cached;
        Cost t;
        const auto& prims = model.meshes[meshIndex].primitives;
        for (std::size_t p = 0; p < prims.size(); ++p) {
            const auto& prim = prims[p];
            if (!isTriangles(prim.mode)) continue;
            const std::string el =
                "meshes[" + std::to_string(meshIndex) + "].primitives[" + std::to_string(p) + "]";
            auto pos = prim.attributes.find("POSITION");
            if (pos == prim.attributes.end()) fail(path, el + " has no POSITION attribute");
            for (int a : {pos->second, prim.indices})
                if (a != -1 && (a < 0 || a >= int(model.accessors.size())))
                    fail(path, el + ": accessor " + std::to_string(a) + " does not exist");
            for (int a : {pos->second, prim.indices})
                if (a >= 0) countFits(a);
            const std::uint64_t vertices = model.accessors[pos->second].count;
            const std::uint64_t counted =
                prim.indices >= 0 ? model.accessors[prim.indices].count : vertices;
            t.triangles =
                saturatingAdd(t.triangles, trianglesOf(prim.mode == -1 ? 4 : prim.mode, counted));
            t.vertices = saturatingAdd(t.vertices, vertices);
        }
        return *(cached = t);
    };
    std::uint64_t triangles = 0, vertices = 0;
    std::vector<char> onPath(model.nodes.size(), 0);
    std::function<void(int, const glm::dmat4&, int, const std::string&)> visit =
        [&](int nodeIndex, const glm::dmat4& parent, int depth, const std::string& from) {
            if (nodeIndex < 0 || nodeIndex >= int(model.nodes.size()))
                fail(path, from + ": node " + std::to_string(nodeIndex) + " does not exist");
            const std::string el = "nodes[" + std::to_string(nodeIndex) + "]";
            if (onPath[nodeIndex])
                fail(path, el + " is its own ancestor (the node graph has a cycle)");
            if (depth > kMaxDepth)
                fail(path, el + " is nested deeper than " + std::to_string(kMaxDepth));
            if (instances.size() + 1 > limits.nodeInstances)
                overLimit(path, "expanding the node tree reaches " + el + " as instance",
                          instances.size() + 1, limits.nodeInstances,
                          &protocol::SceneLimits::nodeInstances);
            const auto& node = model.nodes[nodeIndex];
            glm::dmat4 world = parent * nodeMatrix(node);
            instances.push_back({nodeIndex, world});
            if (node.mesh >= int(model.meshes.size()))
                fail(path, el + ": mesh " + std::to_string(node.mesh) + " does not exist");
            if (node.mesh >= 0) {
                const Cost c = costOfMesh(node.mesh);
                triangles = saturatingAdd(triangles, c.triangles);
                vertices = saturatingAdd(vertices, c.vertices);
                if (triangles > limits.triangles)
                    overLimit(path, "instancing " + el + " brings the triangles to", triangles,
                              limits.triangles, &protocol::SceneLimits::triangles);
                // Vertices are instanced too; more than three per allowed triangle is no real
                // model.
                if (vertices > 3 * limits.triangles)
                    overLimit(path, "instancing " + el + " brings the vertices to", vertices,
                              3 * limits.triangles, &protocol::SceneLimits::triangles);
            }
            onPath[nodeIndex] = 1;
            for (int c : node.children) visit(c, world, depth + 1, el + ".children");
            onPath[nodeIndex] = 0;
        };
    int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (!model.scenes.empty()) {
        if (sceneIndex >= int(model.scenes.size()))
            fail(path, "scene " + std::to_string(sceneIndex) + " does not exist");
        for (int n : model.scenes[sceneIndex].nodes)
            visit(n, glm::dmat4(1.0), 0, "scenes[" + std::to_string(sceneIndex) + "].nodes");
    } else {
        // No scene: glTF leaves it to the application; the roots (nodes nobody parents) are drawn.
        std::vector<char> child(model.nodes.size(), 0);
        for (const auto& n : model.nodes)
            for (int c : n.children)
                if (c >= 0 && c < int(child.size())) child[c] = 1;
        for (int i = 0; i < int(model.nodes.size()); ++i)
            if (!child[i]) visit(i, glm::dmat4(1.0), 0, "nodes");
    }

    // Decode each mesh once, then place its instances.
    // More elements than three per allowed triangle, or than a uint32 index can reach, is refused.
    Reader rd{model, path, quantized,
              std::min<std::uint64_t>(3 * limits.triangles + 3, 1ull << 32)};
    std::vector<std::optional<std::vector<Decoded>>> decoded(model.meshes.size());
    auto decodeMesh = [&](int meshIndex) -> const std::vector<Decoded>& {
        auto& slot = decoded[meshIndex];
        if (slot) return *slot;
        slot.emplace();
        const auto& prims = model.meshes[meshIndex].primitives;
        for (std::size_t p = 0; p < prims.size(); ++p) {
            const auto& prim = prims[p];
            if (!isTriangles(prim.mode)) continue;
            const std::string el =
                "meshes[" + std::to_string(meshIndex) + "].primitives[" + std::to_string(p) + "]";
            Decoded d;
            auto attr = [&](const char* name) {
                auto a = prim.attributes.find(name);
                return a == prim.attributes.end() ? -1 : a->second;
            };
            const int posIndex = attr("POSITION");
            if (posIndex < 0) fail(path, el + " has no POSITION attribute");
            auto P = rd.read<float>(posIndex, 3, false, el + " POSITION");
            const std::size_t n = P.size() / 3;
            auto sameCount = [&](const std::vector<float>& v, int comps, const char* name) {
                if (!v.empty() && v.size() != n * std::size_t(comps))
                    fail(path, el + ": " + name + " has " + std::to_string(v.size() / comps) +
                                   " elements, POSITION " + std::to_string(n));
            };
            std::vector<float> N, T, UV, C;
            if (int a = attr("NORMAL"); a >= 0) N = rd.read<float>(a, 3, false, el + " NORMAL");
            if (int a = attr("TANGENT"); a >= 0) T = rd.read<float>(a, 4, false, el + " TANGENT");
            if (int a = attr("TEXCOORD_0"); a >= 0)
                UV = rd.read<float>(a, 2, false, el + " TEXCOORD_0");
            int colorComps = 0;
            if (int a = attr("COLOR_0"); a >= 0) {
                colorComps = tinygltf::GetNumComponentsInType(
                    static_cast<uint32_t>(rd.accessor(a, el).type));
                if (colorComps != 3 && colorComps != 4)
                    fail(path, el + ": COLOR_0 must be VEC3 or VEC4");
                C = rd.read<float>(a, colorComps, false, el + " COLOR_0");
            }
            sameCount(N, 3, "NORMAL");
            sameCount(T, 4, "TANGENT");
            sameCount(UV, 2, "TEXCOORD_0");
            sameCount(C, std::max(colorComps, 1), "COLOR_0");
            std::vector<std::uint32_t> raw;
            if (prim.indices >= 0) {
                raw = rd.read<std::uint32_t>(prim.indices, 1, true, el + " indices");
            } else {
                raw.resize(n);
                for (std::size_t i = 0; i < n; ++i) raw[i] = static_cast<std::uint32_t>(i);
            }
            const int mode = prim.mode == -1 ? 4 : prim.mode;
            if (mode == 4 && raw.size() % 3)
                fail(path, el + ": " + std::to_string(raw.size()) +
                               " indices are not a whole number of triangles");
            for (std::size_t i = 0; i < raw.size(); ++i)
                if (raw[i] >= n)
                    fail(path, el + ": index " + std::to_string(raw[i]) + " (at " +
                                   std::to_string(i) + ") is out of range (the primitive has " +
                                   std::to_string(n) + " vertices)");
            d.idx = toList(mode, raw);
            d.pos.resize(n);
            for (std::size_t i = 0; i < n; ++i) {
                d.pos[i] = glm::vec3(P[i * 3], P[i * 3 + 1], P[i * 3 + 2]);
                if (!finite(d.pos[i]))
                    fail(path, "accessors[" + std::to_string(posIndex) + "] (" + el +
                                   " POSITION): vertex " + std::to_string(i) +
                                   " has a non-finite position");
            }
            if (!N.empty()) {
                d.nrm.resize(n);
                for (std::size_t i = 0; i < n; ++i)
                    d.nrm[i] = glm::vec3(N[i * 3], N[i * 3 + 1], N[i * 3 + 2]);
            }
            if (!T.empty()) {
                d.tan.resize(n);
                for (std::size_t i = 0; i < n; ++i)
                    d.tan[i] = glm::vec4(T[i * 4], T[i * 4 + 1], T[i * 4 + 2], T[i * 4 + 3]);
            }
            if (!UV.empty()) {
                d.uv.resize(n);
                for (std::size_t i = 0; i < n; ++i) {
                    d.uv[i] = glm::vec2(UV[i * 2], UV[i * 2 + 1]);
                    if (!std::isfinite(d.uv[i].x) || !std::isfinite(d.uv[i].y))
                        d.uv[i] = glm::vec2(0);
                }
            }
            if (!C.empty()) {
                d.col.resize(n);
                for (std::size_t i = 0; i < n; ++i) {
                    glm::vec4 c(1.0f);
                    for (int k = 0; k < colorComps; ++k) c[k] = clamp01(C[i * colorComps + k], 1.0);
                    d.col[i] = c;
                }
            }
            if (prim.material >= defaultMaterial)
                fail(path, el + ": material " + std::to_string(prim.material) + " does not exist");
            d.material = prim.material >= 0 ? prim.material : defaultMaterial;
            slot->push_back(std::move(d));
        }
        return *slot;
    };

    // Pass 1, in double: the drawn bounds decide whether to re-centre (precision) or refuse.
    glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
    for (const auto& inst : instances) {
        const auto& node = model.nodes[inst.node];
        if (node.mesh < 0) continue;
        for (const auto& d : decodeMesh(node.mesh))
            for (std::size_t i = 0; i < d.pos.size(); ++i) {
                glm::dvec3 p = glm::dvec3(inst.world * glm::dvec4(glm::dvec3(d.pos[i]), 1.0));
                if (!finite(p))
                    fail(path, "nodes[" + std::to_string(inst.node) +
                                   "]: its transform puts vertex " + std::to_string(i) +
                                   " at a non-finite position");
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
            }
    }
    if (lo.x > hi.x) {
        bool anyMesh = false;
        for (const auto& inst : instances) anyMesh |= model.nodes[inst.node].mesh >= 0;
        fail(path, anyMesh
                       ? "contains no triangles (only points or lines, which Bodhi does not draw)"
                       : "contains no triangles (no node of its scene has a mesh)");
    }
    const glm::dvec3 ext = hi - lo;
    const double size = std::max({ext.x, ext.y, ext.z});
    const double far = std::max({std::abs(lo.x), std::abs(lo.y), std::abs(lo.z), std::abs(hi.x),
                                 std::abs(hi.y), std::abs(hi.z)});
    if (!(size > 0.0))
        fail(path, "every drawn vertex is at one point (a zero scale?): nothing would be visible");
    if (size < kMinSceneSize || size > kMaxSceneSize)
        fail(path, "the drawn scene is " + std::to_string(size) +
                       " units across; Bodhi renders scenes " + std::to_string(kMinSceneSize) +
                       " to " + std::to_string(kMaxSceneSize) + " units across");
    if (far / size > kRecentreRatio) scene.origin = (lo + hi) * 0.5;

    bool anyColor = false;
    for (const auto& inst : instances) {
        const auto& node = model.nodes[inst.node];
        if (node.mesh < 0) continue;
        const std::string el = "nodes[" + std::to_string(inst.node) + "]";
        const glm::dmat4& world = inst.world;
        const glm::dmat3 linear(world);
        const double det = glm::determinant(linear);
        const bool mirrored = det < 0;  // a mirroring transform flips the winding (glTF §3.7.4)
        glm::dmat3 normalMat = glm::transpose(glm::inverse(linear));
        for (const auto& d : decodeMesh(node.mesh)) {
            const std::size_t n = d.pos.size();
            std::vector<Vertex> verts(n);
            bool needNormals = d.nrm.empty(), needTangents = d.tan.empty();
            for (std::size_t i = 0; i < n; ++i) {
                glm::dvec3 p =
                    glm::dvec3(world * glm::dvec4(glm::dvec3(d.pos[i]), 1.0)) - scene.origin;
                verts[i].position = glm::vec3(p);  // finite: the bounds were checked in pass 1
                if (!d.nrm.empty()) {
                    glm::dvec3 nn = normalMat * glm::dvec3(d.nrm[i]);
                    double len = glm::length(nn);
                    if (!std::isfinite(len) || len < 1e-12) needNormals = true;  // repaired below
                    verts[i].normal =
                        std::isfinite(len) && len >= 1e-12 ? glm::vec3(nn / len) : glm::vec3(0);
                }
                if (!d.uv.empty()) verts[i].uv = d.uv[i];
                if (!d.tan.empty()) {
                    glm::dvec3 t = linear * glm::dvec3(glm::vec3(d.tan[i]));
                    double len = glm::length(t);
                    if (!std::isfinite(len) || len < 1e-12) needTangents = true;
                    verts[i].tangent =
                        glm::vec4(std::isfinite(len) && len >= 1e-12 ? glm::vec3(t / len)
                                                                     : glm::vec3(1, 0, 0),
                                  d.tan[i].w < 0 ? -1.0f : 1.0f);
                }
            }
            std::vector<std::uint32_t> idx = d.idx;
            if (mirrored)
                for (std::size_t i = 0; i + 2 < idx.size(); i += 3)
                    std::swap(idx[i + 1], idx[i + 2]);
            std::vector<glm::vec4> col = d.col;
            if (d.nrm.empty()) {
                // glTF 2.0 §3.7.2.1: without NORMAL a client must use flat normals. Each
                // triangle gets its own three vertices (at most 3 per counted triangle).
                std::vector<Vertex> flat;
                std::vector<glm::vec4> flatCol;
                flat.reserve(idx.size());
                for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
                    const glm::vec3 a = verts[idx[i]].position, b = verts[idx[i + 1]].position,
                                    c = verts[idx[i + 2]].position;
                    const glm::vec3 fn = glm::cross(b - a, c - a);
                    const float len = glm::length(fn);
                    const glm::vec3 nrm =
                        len > 1e-30f && std::isfinite(len) ? fn / len : glm::vec3(0, 1, 0);
                    for (int k = 0; k < 3; ++k) {
                        flat.push_back(verts[idx[i + k]]);
                        flat.back().normal = nrm;
                        if (!col.empty()) flatCol.push_back(col[idx[i + k]]);
                    }
                }
                verts = std::move(flat);
                col = std::move(flatCol);
                idx.resize(verts.size());
                for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<std::uint32_t>(i);
            } else if (needNormals) {
                generateNormals(verts, idx);  // repairs the unusable ones
            }
            if (needTangents) generateTangents(verts, idx);
            if (!col.empty() && !anyColor) {
                anyColor = true;
                scene.colors.assign(scene.vertices.size(), glm::vec4(1.0f));
            }
            Mesh mesh;
            mesh.firstIndex = static_cast<std::uint32_t>(scene.indices.size());
            mesh.indexCount = static_cast<std::uint32_t>(idx.size());
            mesh.material = d.material;
            const auto base = static_cast<std::uint32_t>(scene.vertices.size());
            for (const auto& v : verts) scene.bounds.add(v.position);
            scene.vertices.insert(scene.vertices.end(), verts.begin(), verts.end());
            if (anyColor) {
                if (col.empty())
                    scene.colors.resize(scene.vertices.size(), glm::vec4(1.0f));
                else
                    scene.colors.insert(scene.colors.end(), col.begin(), col.end());
            }
            for (std::uint32_t i : idx) scene.indices.push_back(base + i);
            if (mesh.indexCount) scene.meshes.push_back(mesh);
        }
    }
    if (scene.indices.empty()) fail(path, "contains no triangles (every primitive is empty)");
    return scene;
}

void generateNormals(std::vector<Vertex>& v, const std::vector<uint32_t>& idx) {
    std::vector<glm::vec3> acc(v.size(), glm::vec3(0));
    for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
        glm::vec3 a = v[idx[i]].position, b = v[idx[i + 1]].position, c = v[idx[i + 2]].position;
        glm::vec3 n = glm::cross(b - a, c - a);  // length = 2 * area: area weighting for free
        for (int k = 0; k < 3; ++k) acc[idx[i + k]] += n;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
        float len = glm::length(acc[i]);
        v[i].normal = len > 1e-30f && std::isfinite(len) ? acc[i] / len : glm::vec3(0, 1, 0);
    }
}

void generateTangents(std::vector<Vertex>& v, const std::vector<uint32_t>& idx) {
    std::vector<glm::vec3> tan(v.size(), glm::vec3(0)), bit(v.size(), glm::vec3(0));
    for (std::size_t i = 0; i + 2 < idx.size(); i += 3) {
        const Vertex &a = v[idx[i]], &b = v[idx[i + 1]], &c = v[idx[i + 2]];
        glm::vec3 e1 = b.position - a.position, e2 = c.position - a.position;
        glm::vec2 d1 = b.uv - a.uv, d2 = c.uv - a.uv;
        float det = d1.x * d2.y - d2.x * d1.y;
        if (std::abs(det) < 1e-12f) continue;
        float r = 1.0f / det;
        glm::vec3 t = (e1 * d2.y - e2 * d1.y) * r, bt = (e2 * d1.x - e1 * d2.x) * r;
        for (int k = 0; k < 3; ++k) {
            tan[idx[i + k]] += t;
            bit[idx[i + k]] += bt;
        }
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
        glm::vec3 n = v[i].normal;
        glm::vec3 t = tan[i] - n * glm::dot(n, tan[i]);  // Gram-Schmidt
        float len = glm::length(t);
        if (!(len > 1e-12f) || !std::isfinite(len)) {
            // No usable UVs: any unit vector orthogonal to n keeps the TBN valid.
            glm::vec3 ref = std::abs(n.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
            t = glm::normalize(glm::cross(ref, n));
            v[i].tangent = glm::vec4(t, 1.0f);
            continue;
        }
        t /= len;
        float w = glm::dot(glm::cross(n, t), bit[i]) < 0.0f ? -1.0f : 1.0f;
        v[i].tangent = glm::vec4(t, w);
    }
}

}  // namespace bodhi::scene
