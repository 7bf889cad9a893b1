// The knob table (core/Knobs.h) drives JSON, the schema endpoint and the docs (validation is
// tests/core/ValidateTest.cpp); nothing else in the tree keeps its own copy of a range.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "core/Knobs.h"
#include "protocol/Json.h"
#include "protocol/Schema.h"

using namespace bodhi::core;
using namespace bodhi::protocol;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A value inside the knob's range that is not its default.
double otherValue(const QualityKnob& k) {
    const double d = k.defaultValue();
    if (k.kind() == QualityKnob::Kind::Bool) return d != 0 ? 0 : 1;
    if (k.kind() == QualityKnob::Kind::Enum) return d == 0 ? 1 : 0;
    const double v = d == k.range.hi ? k.range.lo + (k.range.loOpen ? 1e-3 : 0) : k.range.hi;
    return k.kind() == QualityKnob::Kind::Int ? double(int(v)) : v;
}

// Replaces the text between the lines holding `begin` and `end` (markers kept).
bool spliceBlock(std::string& doc, std::string_view begin, std::string_view end,
                 const std::string& body, std::string* found) {
    auto b = doc.find(begin);
    if (b == std::string::npos) return false;
    b = doc.find('\n', b) + 1;
    auto e = doc.find(end, b);
    if (e == std::string::npos) return false;
    e = doc.rfind('\n', e) + 1;
    if (found) *found = doc.substr(b, e - b);
    doc.replace(b, e - b, body);
    return true;
}

bool blessing() {
    const char* b = std::getenv("BODHI_BLESS");
    return b && *b && std::string(b) != "0";
}

// The generated block of `file` between the markers must equal `body`; BODHI_BLESS=1 rewrites it.
void expectBlock(const fs::path& file, std::string_view begin, std::string_view end,
                 const std::string& body) {
    std::string doc = slurp(file), found;
    ASSERT_TRUE(spliceBlock(doc, begin, end, body, &found)) << file << " lacks " << begin;
    if (blessing() && found != body) {
        std::ofstream(file, std::ios::binary) << doc;
        return;
    }
    EXPECT_EQ(found, body) << file << " is stale: run this test with BODHI_BLESS=1";
}

const fs::path kSource = BODHI_SOURCE_DIR;

}  // namespace

TEST(Knobs, EveryKnobRoundTripsThroughJsonUnderItsWireName) {
    for (const auto& k : kQualityKnobs) {
        Quality q;
        k.set(q, otherValue(k));
        const auto j = qualityToJson(q);
        ASSERT_TRUE(j.contains(std::string(k.wire))) << k.wire;
        const Quality back = qualityFromJson(j);
        EXPECT_EQ(k.get(back), k.get(q)) << k.wire;
        EXPECT_NE(k.get(back), k.defaultValue()) << k.wire;
    }
    EXPECT_EQ(qualityToJson(Quality{}).size(), kQualityKnobs.size());
}

// The schema endpoint read as a client reads it (names, types, ranges, values, defaults), checked
// against what the request parser and validator do with frames built from it: the advertised
// bounds are accepted, one step past them is refused naming the knob, every advertised enum value
// is accepted and no other, and a frame that omits the knob gets the advertised default.
TEST(Knobs, TheSchemaEndpointAdvertisesWhatRequestsAreHeldTo) {
    const auto s = nlohmann::json::parse(schemaJson().dump());
    const auto omitted = toJson(parseFrameDesc("{}"))["quality"];
    auto verdict = [](const std::string& name, const nlohmann::json& v) -> std::string {
        try {
            validate(frameDescFromJson({{"quality", {{name, v}}}}));
            return "";
        } catch (const ValidationError& e) {
            return e.field;
        }
    };
    int numeric = 0, enums = 0;
    for (const auto& k : s["quality"]) {
        const std::string name = k["name"], type = k["type"];
        const std::string path = "quality." + name;
        EXPECT_EQ(k["default"], omitted[name]) << name;
        if (type == "integer" || type == "number") {
            ++numeric;
            const auto& r = k["range"];
            const double step = type == "integer" ? 1 : 1e-3;
            ASSERT_TRUE(r.contains("max")) << name;
            const double hi = r["max"], lo = r["min"];
            const bool hiOpen = r.value("max_open", false), loOpen = r.value("min_open", false);
            auto value = [&](double v) {
                return type == "integer" ? nlohmann::json(std::int64_t(v)) : nlohmann::json(v);
            };
            EXPECT_EQ(verdict(name, value(hiOpen ? hi - step : hi)), "") << name << " at its max";
            EXPECT_EQ(verdict(name, value(hiOpen ? hi : hi + step)), path) << name << " past max";
            {
                EXPECT_EQ(verdict(name, value(loOpen ? lo + step : lo)), "") << name << " at min";
                EXPECT_EQ(verdict(name, value(loOpen ? lo : lo - step)), path) << name;
            }
        } else if (k.contains("values")) {
            ++enums;
            for (const auto& v : k["values"]) EXPECT_EQ(verdict(name, v), "") << name << " " << v;
            EXPECT_NE(verdict(name, "no_such_value"), "") << name;
        } else {
            EXPECT_EQ(type, "boolean") << name;
            EXPECT_EQ(verdict(name, !k["default"].get<bool>()), "") << name;
        }
    }
    EXPECT_GE(numeric, 3);
    EXPECT_GE(enums, 3);
}

TEST(Knobs, ProtocolMdFieldTableIsTheGeneratedOne) {
    expectBlock(kSource / "protocol/PROTOCOL.md", "<!-- generated:fields begin",
                "<!-- generated:fields end", fieldTableMarkdown());
}

TEST(Knobs, OpenApiQualitySchemaIsTheGeneratedOne) {
    expectBlock(kSource / "protocol/openapi.yaml", "# generated:quality begin",
                "# generated:quality end", qualityOpenApiYaml("        "));
}

// Each numeric FrameDesc property of openapi.yaml states the range and default of kFieldRanges.
TEST(Knobs, OpenApiFieldRangesMatchTheTable) {
    const fs::path file = kSource / "protocol/openapi.yaml";
    std::istringstream in(slurp(file));
    std::string line, out;
    std::vector<std::pair<std::size_t, std::string>> stack;  // indent, key
    bool inDesc = false, changed = false;
    int checked = 0;
    const std::regex key(R"(^(\s*)([A-Za-z_]+):(.*)$)");
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_match(line, m, key)) {
            const std::size_t indent = m[1].length();
            while (!stack.empty() && stack.back().first >= indent) stack.pop_back();
            stack.emplace_back(indent, m[2]);
            if (indent == 4) inDesc = m[2] == "FrameDesc";
            std::string path;  // under FrameDesc, "properties" levels dropped
            for (std::size_t i = 3; inDesc && i < stack.size(); ++i)
                if (stack[i].second != "properties")
                    path += (path.empty() ? "" : ".") + stack[i].second;
            for (const FieldRange* f : kFieldRanges)
                if (inDesc && path == f->path && f != &field::kCoordinate &&
                    f != &field::kLightColor) {
                    ++checked;
                    const std::string want =
                        std::string(m[1]) + std::string(m[2]) + ": " + openApiProperty(*f);
                    if (line != want) {
                        if (blessing())
                            line = want, changed = true;
                        else
                            ADD_FAILURE() << "openapi.yaml: " << line << "\n   want: " << want;
                    }
                }
        }
        out += line + "\n";
    }
    EXPECT_GE(checked, 10) << "the FrameDesc properties were not found in openapi.yaml";
    if (changed) std::ofstream(file, std::ios::binary) << out;
}

// Each range appears in one definition. A line elsewhere that names a
// field (in any spelling) and states a range for it is a stray copy that can drift.
TEST(Knobs, NoOtherFileStatesARangeOfAKnobOrField) {
    std::vector<std::pair<std::string, std::string>> tokens;  // squashed token, what
    auto squash = [](std::string s) {
        std::string o;
        for (char c : s)
            if (c != '_' && c != '-' && c != ' ') o += char(std::tolower(c));
        return o;
    };
    for (const auto& k : kQualityKnobs)
        if (k.kind() == QualityKnob::Kind::Int || k.kind() == QualityKnob::Kind::Float)
            tokens.emplace_back(squash(std::string(k.wire)), std::string(k.wire));
    for (const char* t : {"fov", "exposure", "jpegquality", "shadowmap", "pointlights", "bleed",
                          "maximagesize", "imagesize"})
        tokens.emplace_back(t, t);
    // [lo, hi], (lo, hi), lo..hi, "lo, hi)" in a call, and OpenAPI minimum/maximum.
    const std::string n = R"(-?\d+(?:\.\d+)?(?:e-?\d+)?f?)";
    const std::regex rangeShape("(?:[\\[(]\\s*" + n + "\\s*,\\s*" + n + "\\s*[\\])]|" + n +
                                "\\s*\\.\\.\\s*" + n + "|" + n + "\\s*,\\s*" + n +
                                "\\s*\\)|minimum:\\s*" + n + ".*maximum:)");
    const std::vector<std::string> roots = {"core",     "protocol", "app",   "accuracy",
                                            "server",   "renderer", "loadtest", "codec",
                                            "web-client/src", "tools", "docs",  "deploy"};
    const std::vector<std::string> exts = {".cpp", ".h",  ".js",   ".html", ".md",   ".yaml",
                                           ".sh",  ".py", ".glsl", ".comp", ".frag", ".vert"};
    // openapi.yaml's field lines are copies that OpenApiFieldRangesMatchTheTable checks.
    std::vector<std::string> checked;
    for (const FieldRange* f : kFieldRanges) {
        const std::string path(f->path);
        checked.push_back(path.substr(path.rfind('.') + 1) + ": " + openApiProperty(*f));
    }
    const std::regex number(n);
    std::vector<std::string> strays;
    auto scan = [&](const fs::path& p) {
        const std::string rel = fs::relative(p, kSource).string();
        if (rel == "core/Knobs.h") return;  // the definition
        std::istringstream in(slurp(p));
        bool generated = false;
        int lineNo = 0;
        for (std::string line; std::getline(in, line);) {
            ++lineNo;
            if (line.find("generated:") != std::string::npos) {
                generated = line.find(" begin") != std::string::npos;
                continue;
            }
            std::smatch m;
            if (generated || !std::regex_search(line, m, rangeShape)) continue;
            // Not ranges: "0, 0)" and the like, random test inputs.
            std::set<std::string> values;
            const std::string shape = m.str();
            for (auto i = std::sregex_iterator(shape.begin(), shape.end(), number);
                 i != std::sregex_iterator(); ++i)
                values.insert(i->str());
            if (values.size() < 2 || line.find("uniform(") != std::string::npos) continue;
            const auto text = line.find_first_not_of(' ');
            if (std::find(checked.begin(), checked.end(),
                          line.substr(text == std::string::npos ? 0 : text)) != checked.end())
                continue;
            const std::string sq = squash(line);
            for (const auto& [t, what] : tokens)
                if (sq.find(t) != std::string::npos) {
                    strays.push_back(rel + ":" + std::to_string(lineNo) + " (" + what +
                                     "): " + line.substr(0, 160));
                    break;
                }
        }
    };
    for (const auto& r : roots) {
        if (!fs::exists(kSource / r)) continue;
        for (auto it = fs::recursive_directory_iterator(kSource / r);
             it != fs::recursive_directory_iterator(); ++it) {
            const auto name = it->path().filename().string();
            if (it->is_directory() && (name == "node_modules" || name == "dist")) {
                it.disable_recursion_pending();
                continue;
            }
            if (it->is_regular_file() &&
                std::find(exts.begin(), exts.end(), it->path().extension().string()) != exts.end())
                scan(it->path());
        }
    }
    scan(kSource / "README.md");
    std::string all;
    for (const auto& s : strays) all += "\n  " + s;
    EXPECT_TRUE(strays.empty()) << "ranges stated outside core/Knobs.h:" << all;
}
