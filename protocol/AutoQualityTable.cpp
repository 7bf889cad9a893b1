#include "protocol/AutoQualityTable.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "protocol/Json.h"
#include "protocol/Knobs.h"
#include "protocol/Paths.h"

#ifndef BODHI_DEFAULT_AUTO_QUALITY
#define BODHI_DEFAULT_AUTO_QUALITY "accuracy/auto_default.json"
#endif

namespace bodhi::protocol {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& what) {
    throw std::runtime_error(what);
}

int intOf(const json& v, const std::string& what) {
    if (!v.is_number_integer()) bad(what + " must be an integer");
    const auto i = v.get<std::int64_t>();
    if (i < -1000000 || i > 1000000) bad(what + " is out of range");
    return static_cast<int>(i);
}

float floatOf(const json& v, const std::string& what) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) bad(what + " must be a number");
    return static_cast<float>(v.get<double>());
}

bool boolOf(const json& v, const std::string& what) {
    if (!v.is_boolean()) bad(what + " must be true or false");
    return v.get<bool>();
}

AutoQualityEntry readEntry(const json& j, const std::string& what) {
    if (!j.is_object()) bad(what + " must be an object");
    AutoQualityEntry e;
    auto scene = j.find("scene");
    if (scene == j.end() || !scene->is_string()) bad(what + ".scene must be a string");
    e.scene = scene->get<std::string>();
    if (auto t = j.find("target"); t != j.end() && t->is_string()) e.target = t->get<std::string>();
    auto q = j.find("quality");
    if (q == j.end()) bad(what + ".quality is missing");
    try {
        e.quality = qualityFromJson(*q);
    } catch (const ValidationError& v) {
        bad(what + ": " + v.field + " " + v.what());
    }
    // Files from before the knob table spelled these in camelCase: refuse rather than ignore.
    for (const char* old : {"jpegQuality", "resolutionScale", "metAll"})
        if (j.contains(old)) bad(what + "." + old + ": renamed to its snake_case form");
    if (auto v = j.find("jpeg_quality"); v != j.end())
        e.jpegQuality = intOf(*v, what + ".jpeg_quality");
    if (auto v = j.find("resolution_scale"); v != j.end())
        e.resolutionScale = floatOf(*v, what + ".resolution_scale");
    if (auto v = j.find("met_all"); v != j.end()) e.metAll = boolOf(*v, what + ".met_all");
    const auto w = j.find("width"), h = j.find("height");
    if ((w == j.end()) != (h == j.end()))
        bad(what + ": width and height come together (the frame size the choice was measured at)");
    if (w != j.end()) {
        e.width = intOf(*w, what + ".width");
        e.height = intOf(*h, what + ".height");
    }
    // The same ranges as any client's desc: a table cannot smuggle in what a request may not.
    FrameDesc probe;
    probe.scene = e.scene;
    probe.width = e.width;
    probe.height = e.height;
    probe.quality = e.quality;
    probe.jpegQuality = e.jpegQuality;
    try {
        validate(probe);
    } catch (const ValidationError& v) {
        bad(what + ": " + v.field + " " + v.what());
    }
    return e;
}

}  // namespace

AutoQualityTable AutoQualityTable::fromJson(const json& doc, std::string source) {
    AutoQualityTable t;
    t.mSource = std::move(source);
    const json list = doc.is_array() ? doc : json::array({doc});
    for (std::size_t i = 0; i < list.size(); ++i)
        t.mEntries.push_back(readEntry(list[i], "entry " + std::to_string(i)));
    if (t.mEntries.empty()) bad("no entries");
    t.mError.clear();
    return t;
}

AutoQualityTable AutoQualityTable::load(const std::string& path) {
    AutoQualityTable t;
    t.mSource = path;
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        t.mError = "quality=auto table " + path + " cannot be read; run bodhi quality";
        return t;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    try {
        return fromJson(json::parse(ss.str()), path);
    } catch (const std::exception& e) {
        t.mError = "quality=auto table " + path + " is not valid: " + e.what();
        return t;
    }
}

const AutoQualityEntry* AutoQualityTable::find(const std::string& scene, int width,
                                               int height) const {
    // Step 2: the target, "asked" if the scene has one, else its first entry's.
    const std::string* target = nullptr;
    for (const auto& e : mEntries) {
        if (e.scene != scene) continue;
        if (!target) target = &e.target;
        if (e.target == "asked") {
            target = &e.target;
            break;
        }
    }
    if (!target) return nullptr;
    // Step 3: nearest in pixel count on a log scale; ties to the larger size, then the earlier.
    const double want = std::log(double(std::max(width, 1)) * std::max(height, 1));
    const AutoQualityEntry* best = nullptr;
    double bestDistance = 0.0, bestPixels = 0.0;
    for (const auto& e : mEntries) {
        if (e.scene != scene || e.target != *target) continue;
        const double pixels = double(e.width) * e.height;
        const double distance = std::abs(std::log(pixels) - want);
        // 1e-9: two sizes the same ratio away (640x360 and 160x90 from 320x180) are a tie.
        if (!best || distance < bestDistance - 1e-9 ||
            (distance < bestDistance + 1e-9 && pixels > bestPixels)) {
            best = &e;
            bestDistance = distance;
            bestPixels = pixels;
        }
    }
    return best;
}

const AutoQualityEntry* AutoQualityTable::find(const std::string& scene) const {
    return find(scene, kUnsizedEntryWidth, kUnsizedEntryHeight);
}

const AutoQualityEntry* AutoQualityTable::entryFor(const std::string& scene, int width,
                                                   int height) const {
    if (const auto* e = find(scene, width, height)) return e;
    return find("default", width, height);
}

std::string AutoQualityTable::fallbackNote(const std::string& scene) const {
    if (find(scene) || !find("default")) return {};
    return "no quality=auto table for scene '" + scene.substr(0, 64) +
           "': using the default scene's (run bodhi quality on it for its own)";
}

void AutoQualityTable::check(const FrameDesc& desc) const {
    if (!desc.autoQuality) return;
    if (!loaded()) throw AutoQualityUnavailable(mError);
    if (!entryFor(desc.scene, desc.width, desc.height))
        throw ValidationError("quality", "no quality=auto table for scene '" +
                                             desc.scene.substr(0, 64) +
                                             "'; run bodhi quality on it");
}

const AutoQualityEntry* AutoQualityTable::apply(FrameDesc& desc) const {
    check(desc);
    if (!desc.autoQuality) return nullptr;
    const AutoQualityEntry* e = entryFor(desc.scene, desc.width, desc.height);
    desc.quality = e->quality;
    desc.jpegQuality = e->jpegQuality;
    return e;
}

std::string defaultAutoQualityPath(std::string_view dataDir) {
    return dataPath(dataDir, "auto_default.json", BODHI_DEFAULT_AUTO_QUALITY);
}

std::string describeQuality(const FrameDesc& d) {
    // The knobs quality=auto chooses (those `bodhi quality` sweeps without a history), then the
    // JPEG quality.
    std::string s;
    for (const auto& k : kQualityKnobs) {
        if (k.sweep.empty() || k.needsHistory) continue;
        s += std::string(k.wire) + "=" + knobText(k, d.quality) + ",";
    }
    return s + "jpeg_quality=" + std::to_string(d.jpegQuality);
}

std::string measuredSize(const AutoQualityEntry& e) {
    return std::to_string(e.width) + "x" + std::to_string(e.height);
}

}  // namespace bodhi::protocol
