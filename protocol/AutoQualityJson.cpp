#include "protocol/AutoQualityJson.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "protocol/Json.h"

namespace bodhi::protocol {
using namespace core;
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

AutoQualityTable autoQualityTableFromJson(const json& doc, std::string source) {
    const json list = doc.is_array() ? doc : json::array({doc});
    std::vector<AutoQualityEntry> entries;
    for (std::size_t i = 0; i < list.size(); ++i)
        entries.push_back(readEntry(list[i], "entry " + std::to_string(i)));
    if (entries.empty()) bad("no entries");
    return AutoQualityTable(std::move(entries), std::move(source));
}

AutoQualityTable loadAutoQualityTable(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return AutoQualityTable::unavailable(
            path, "quality=auto table " + path + " cannot be read; run bodhi quality");
    std::ostringstream ss;
    ss << in.rdbuf();
    try {
        return autoQualityTableFromJson(json::parse(ss.str()), path);
    } catch (const std::exception& e) {
        return AutoQualityTable::unavailable(
            path, "quality=auto table " + path + " is not valid: " + e.what());
    }
}

}  // namespace bodhi::protocol
