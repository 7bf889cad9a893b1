#include "protocol/Json.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/Knobs.h"
#include "protocol/Schema.h"

namespace bodhi::protocol {
using namespace core;
namespace {

using nlohmann::json;

std::string join(std::string_view path, std::string_view key) {
    if (path.empty()) return std::string(key);
    std::string s(path);
    s += '.';
    s += key;
    return s;
}

[[noreturn]] void fail(std::string_view path, const std::string& msg) {
    throw ValidationError(std::string(path), msg);
}

// --- type readers: JSON -> C++ value, type checks only (ranges are validate()'s job) ---------

void requireObject(const json& j, std::string_view path) {
    if (!j.is_object()) fail(path, "must be an object");
}

// Rejects keys outside `known`, so a typo ("fov" for "fov_deg") is an error, not a silent default.
void checkKeys(const json& j, std::string_view path,
               std::initializer_list<std::string_view> known) {
    for (const auto& [key, value] : j.items()) {
        bool found = false;
        for (auto k : known) found = found || k == key;
        if (!found) fail(join(path, key), "unknown field");
    }
}

float readFloat(const json& j, std::string_view path) {
    if (!j.is_number()) fail(path, "must be a number");
    const double d = j.get<double>();
    // Finite as a double can still overflow float (1e300): check after narrowing too.
    if (!std::isfinite(d) || !std::isfinite(static_cast<float>(d)))
        fail(path, "must be a finite number");
    return static_cast<float>(d);
}

int readInt(const json& j, std::string_view path) {
    if (!j.is_number_integer()) fail(path, "must be an integer");
    if (j.is_number_unsigned()) {
        const auto u = j.get<std::uint64_t>();
        if (u > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
            fail(path, "integer out of range");
        return static_cast<int>(u);
    }
    const auto v = j.get<std::int64_t>();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
        fail(path, "integer out of range");
    return static_cast<int>(v);
}

bool readBool(const json& j, std::string_view path) {
    if (!j.is_boolean()) fail(path, "must be true or false");
    return j.get<bool>();
}

std::string readString(const json& j, std::string_view path) {
    if (!j.is_string()) fail(path, "must be a string");
    return j.get<std::string>();
}

Vec3 readVec3(const json& j, std::string_view path) {
    if (!j.is_array() || j.size() != 3) fail(path, "must be an array of 3 numbers");
    Vec3 v{};
    for (std::size_t i = 0; i < 3; ++i)
        v[i] = readFloat(j[i], std::string(path) + "[" + std::to_string(i) + "]");
    return v;
}

Stage readStage(const json& j, std::string_view path) {
    const std::string name = readString(j, path);
    auto s = stageFromName(name);
    if (!s) {
        // Clip what we echo back: the name came from an untrusted client.
        throw ValidationError(std::string(path), "unknown stage '" + name.substr(0, 64) + "'",
                              ValidationError::Kind::UnknownStage);
    }
    return *s;
}

template <class E, std::size_t N>
E readEnum(const json& j, std::string_view path, const std::array<std::string_view, N>& names) {
    const std::string s = readString(j, path);
    int i = enumIndex(names, s);
    if (i < 0) {
        std::string list;
        for (auto n : names) list += (list.empty() ? "" : ", ") + std::string(n);
        fail(path, "must be one of " + list);
    }
    return static_cast<E>(i);
}

ImageFormat readFormat(const json& j, std::string_view path) {
    if (j.is_string() && j.get<std::string>() == "jpg") return ImageFormat::Jpeg;
    return readEnum<ImageFormat>(j, path, kImageFormatNames);
}

// Each helper: if `key` is present in object `j`, read it into `out`.
template <class F>
void field(const json& j, std::string_view path, std::string_view key, F&& read) {
    auto it = j.find(std::string(key));
    if (it != j.end()) read(*it, join(path, key));
}

// Reads `key` of object `j` into `out` when present (type checks only).
void get(const json& j, std::string_view path, std::string_view key, float& out) {
    field(j, path, key, [&](const json& v, const std::string& p) { out = readFloat(v, p); });
}
void get(const json& j, std::string_view path, std::string_view key, int& out) {
    field(j, path, key, [&](const json& v, const std::string& p) { out = readInt(v, p); });
}
void get(const json& j, std::string_view path, std::string_view key, Vec3& out) {
    field(j, path, key, [&](const json& v, const std::string& p) { out = readVec3(v, p); });
}

void readCamera(const json& j, const std::string& path, Camera& c) {
    requireObject(j, path);
    checkKeys(j, path, {"eye", "target", "up", "fov_deg", "near", "far"});
    get(j, path, "eye", c.eye), get(j, path, "target", c.target), get(j, path, "up", c.up);
    get(j, path, "fov_deg", c.fovDeg), get(j, path, "near", c.nearPlane);
    get(j, path, "far", c.farPlane);
}

void readLight(const json& j, const std::string& path, DirectionalLight& l) {
    requireObject(j, path);
    checkKeys(j, path, {"direction", "color", "intensity"});
    get(j, path, "direction", l.direction), get(j, path, "color", l.color);
    get(j, path, "intensity", l.intensity);
}

void readPointLights(const json& j, const std::string& path, PointLights& l) {
    requireObject(j, path);
    checkKeys(j, path, {"count", "intensity", "radius"});
    get(j, path, "count", l.count), get(j, path, "intensity", l.intensity);
    get(j, path, "radius", l.radius);
}

// The knobs by their wire names (kQualityKnobs); an unknown key is an error.
void readQuality(const json& j, const std::string& path, Quality& q) {
    requireObject(j, path);
    for (const auto& [key, v] : j.items()) {
        const std::string p = join(path, key);
        const QualityKnob* k = findKnob(key);
        if (!k) fail(p, "unknown field");
        switch (k->kind()) {
            case QualityKnob::Kind::Int:
                k->set(q, readInt(v, p));
                break;
            case QualityKnob::Kind::Float:
                k->set(q, readFloat(v, p));
                break;
            case QualityKnob::Kind::Bool:
                k->set(q, readBool(v, p));
                break;
            case QualityKnob::Kind::Enum: {
                const std::string s = readString(v, p);
                int i = enumIndex(k->names, s);
                if (i < 0) fail(p, "must be one of " + describeValues(*k));
                k->set(q, i);
                break;
            }
        }
    }
}

// Reads every present field of `j` onto `d` (types only).
void readDesc(const json& j, FrameDesc& d) {
    requireObject(j, "");
    checkKeys(j, "",
              {"width", "height", "stage", "stages", "scene", "camera", "light", "point_lights",
               "exposure", "sky", "quality", "format", "jpeg_quality", "jpeg_chroma"});
    if (j.contains("stage") && j.contains("stages"))
        fail("stages", "give either 'stage' or 'stages', not both");
    field(j, "", "width", [&](const json& v, const std::string& p) { d.width = readInt(v, p); });
    field(j, "", "height", [&](const json& v, const std::string& p) { d.height = readInt(v, p); });
    field(j, "", "stage",
          [&](const json& v, const std::string& p) { d.stages = {readStage(v, p)}; });
    field(j, "", "stages", [&](const json& v, const std::string& p) {
        if (!v.is_array()) fail(p, "must be an array of stage names");
        if (v.size() > kStageCount) fail(p, "more entries than there are stages");
        std::vector<Stage> stages;
        for (std::size_t k = 0; k < v.size(); ++k)
            stages.push_back(readStage(v[k], p + "[" + std::to_string(k) + "]"));
        d.stages = std::move(stages);
    });
    field(j, "", "scene", [&](const json& v, const std::string& p) { d.scene = readString(v, p); });
    field(j, "", "camera", [&](const json& v, const std::string& p) {
        if (v.is_null()) {
            d.camera.reset();
            return;
        }
        Camera c = d.camera.value_or(Camera{});
        readCamera(v, p, c);
        d.camera = c;
    });
    field(j, "", "light", [&](const json& v, const std::string& p) { readLight(v, p, d.light); });
    field(j, "", "point_lights",
          [&](const json& v, const std::string& p) { readPointLights(v, p, d.pointLights); });
    field(j, "", "exposure",
          [&](const json& v, const std::string& p) { d.exposure = readFloat(v, p); });
    field(j, "", "sky", [&](const json& v, const std::string& p) { d.sky = readString(v, p); });
    field(j, "", "quality", [&](const json& v, const std::string& p) {
        // "auto" starts from the defaults, so the canonical form ("quality": "auto") round-trips.
        if (v.is_string()) {
            if (v.get<std::string>() != "auto") fail(p, "must be an object or \"auto\"");
            d.autoQuality = true;
            d.quality = Quality{};
            return;
        }
        if (!v.is_object()) fail(p, "must be an object or \"auto\"");
        d.autoQuality = false;
        readQuality(v, p, d.quality);
    });
    field(j, "", "format",
          [&](const json& v, const std::string& p) { d.format = readFormat(v, p); });
    field(j, "", "jpeg_quality",
          [&](const json& v, const std::string& p) { d.jpegQuality = readInt(v, p); });
    field(j, "", "jpeg_chroma", [&](const json& v, const std::string& p) {
        // "444" or the number 444 (what a script writes without thinking of quotes).
        if (v.is_number_integer() && (v.get<std::int64_t>() == 420 || v.get<std::int64_t>() == 444))
            d.jpegChroma = v.get<std::int64_t>() == 444 ? JpegChroma::Full444 : JpegChroma::Sub420;
        else
            d.jpegChroma = readEnum<JpegChroma>(v, p, kJpegChromaNames);
    });
}

// FNV-1a: tiny, deterministic across platforms and runs (std::hash is neither guaranteed).
std::uint64_t fnv1a(std::string_view s) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    return h;
}

}  // namespace

nlohmann::json parseJson(std::string_view text) {
    try {
        return json::parse(text.begin(), text.end());
    } catch (const json::exception& e) {
        throw ValidationError("", std::string("malformed JSON: ") + e.what());
    }
}

FrameDesc frameDescFromJson(const nlohmann::json& j) {
    FrameDesc d;
    applyPatch(d, j);
    return d;
}

FrameDesc parseFrameDesc(std::string_view text) {
    return frameDescFromJson(parseJson(text));
}

void applyPatch(FrameDesc& desc, const nlohmann::json& patch) {
    FrameDesc next = desc;
    readDesc(patch, next);
    validate(next);
    desc = std::move(next);
}

Quality qualityFromJson(const nlohmann::json& j, Quality base, const std::string& path) {
    readQuality(j, path, base);
    return base;
}

nlohmann::json qualityToJson(const Quality& q) {
    json j = json::object();
    for (const auto& k : kQualityKnobs) j[std::string(k.wire)] = knobToJson(k, q);
    return j;
}

nlohmann::json toJson(const FrameDesc& d) {
    json j;
    j["width"] = d.width;
    j["height"] = d.height;
    json stages = json::array();
    for (Stage s : d.stages) stages.push_back(std::string(stageName(s)));
    j["stages"] = std::move(stages);
    j["scene"] = d.scene;
    if (d.camera) {
        const Camera& c = *d.camera;
        j["camera"] = {{"eye", c.eye},        {"target", c.target},  {"up", c.up},
                       {"fov_deg", c.fovDeg}, {"near", c.nearPlane}, {"far", c.farPlane}};
    } else {
        j["camera"] = nullptr;
    }
    j["light"] = {{"direction", d.light.direction},
                  {"color", d.light.color},
                  {"intensity", d.light.intensity}};
    j["point_lights"] = {{"count", d.pointLights.count},
                         {"intensity", d.pointLights.intensity},
                         {"radius", d.pointLights.radius}};
    j["exposure"] = d.exposure;
    j["sky"] = d.sky;
    j["quality"] = d.autoQuality ? json("auto") : qualityToJson(d.quality);
    j["format"] = std::string(formatName(d.format));
    j["jpeg_quality"] = d.jpegQuality;
    j["jpeg_chroma"] = std::string(kJpegChromaNames[std::size_t(d.jpegChroma)]);
    return j;
}

std::uint64_t frameDescHash(const FrameDesc& desc) {
    // nlohmann's object keys are sorted and floats print round-trip exact, so dump() is canonical.
    json j = toJson(desc);
    // An auto desc's knobs are hidden in toJson but decide the image once applied: hash them.
    if (desc.autoQuality) j["auto_applied"] = qualityToJson(desc.quality);
    return fnv1a(j.dump());
}

std::string frameDescHashHex(const FrameDesc& desc) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(frameDescHash(desc)));
    return buf;
}

std::string_view rasterName(Raster r) {
    return kRasterNames[std::size_t(r) < kRasterNames.size() ? std::size_t(r) : 0];
}

std::string_view formatName(ImageFormat f) {
    return kImageFormatNames[std::size_t(f) < kImageFormatNames.size() ? std::size_t(f) : 0];
}

std::string_view formatMime(ImageFormat f) {
    constexpr std::array<std::string_view, 4> kMime{"image/jpeg", "image/png", "image/x-exr",
                                                    "video/h264"};
    static_assert(kMime.size() == kImageFormatNames.size());
    return std::size_t(f) < kMime.size() ? kMime[std::size_t(f)] : "application/octet-stream";
}

}  // namespace bodhi::protocol
