#include "protocol/Schema.h"

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace bodhi::protocol {
using namespace core;
namespace {

const char* typeName(const QualityKnob& k) {
    switch (k.kind()) {
        case QualityKnob::Kind::Int:
            return "integer";
        case QualityKnob::Kind::Float:
            return "number";
        case QualityKnob::Kind::Bool:
            return "boolean";
        case QualityKnob::Kind::Enum:
            return "string";
    }
    return "string";
}

// "type: number, exclusiveMinimum: true, minimum: 0, maximum: 10" (OpenAPI 3.0 bounds).
std::string openApiBounds(const char* type, const Range& r) {
    std::string s = std::string("type: ") + type;
    if (r.loOpen) s += ", exclusiveMinimum: true";
    s += ", minimum: " + numberText(r.lo);
    if (r.hiOpen) s += ", exclusiveMaximum: true";
    s += ", maximum: " + numberText(r.hi);
    return s;
}

nlohmann::json rangeJson(const Range& r) {
    return {{"min", r.lo}, {"max", r.hi}, {"min_open", r.loOpen}, {"max_open", r.hiOpen}};
}

// The defaults of the field ranges, from FrameDesc{} (not copied).
double fieldDefault(const FieldRange& f) {
    const FrameDesc d;
    const Camera c;
    if (&f == &field::kWidth) return d.width;
    if (&f == &field::kHeight) return d.height;
    if (&f == &field::kFovDeg) return c.fovDeg;
    if (&f == &field::kNear) return c.nearPlane;
    if (&f == &field::kFar) return c.farPlane;
    if (&f == &field::kLightIntensity) return d.light.intensity;
    if (&f == &field::kPointLightCount) return d.pointLights.count;
    if (&f == &field::kPointLightIntensity) return d.pointLights.intensity;
    if (&f == &field::kPointLightRadius) return d.pointLights.radius;
    if (&f == &field::kExposure) return d.exposure;
    if (&f == &field::kJpegQuality) return d.jpegQuality;
    return 0;
}

bool hasScalarDefault(const FieldRange& f) {
    return &f != &field::kCoordinate && &f != &field::kLightColor;
}

}  // namespace

nlohmann::json knobToJson(const QualityKnob& k, const Quality& q) {
    const double v = k.get(q);
    switch (k.kind()) {
        case QualityKnob::Kind::Int:
            return int(v);
        case QualityKnob::Kind::Float:
            return float(v);
        case QualityKnob::Kind::Bool:
            return v != 0;
        case QualityKnob::Kind::Enum:
            return std::string(k.name(int(v)));
    }
    return nullptr;
}

nlohmann::json schemaJson() {
    nlohmann::json knobs = nlohmann::json::array();
    for (const auto& k : kQualityKnobs) {
        nlohmann::json j = {{"name", k.wire},
                            {"type", typeName(k)},
                            {"default", knobToJson(k, Quality{})},
                            {"flag", k.flag},
                            {"description", k.description}};
        if (k.kind() == QualityKnob::Kind::Enum)
            j["values"] = std::vector<std::string>(k.names.begin(), k.names.end());
        else if (k.kind() != QualityKnob::Kind::Bool)
            j["range"] = rangeJson(k.range);
        knobs.push_back(std::move(j));
    }
    nlohmann::json fields = nlohmann::json::array();
    for (const FieldRange* f : kFieldRanges) {
        nlohmann::json j = {{"path", f->path},
                            {"flag", f->flag},
                            {"type", f->integer ? "integer" : "number"},
                            {"range", rangeJson(f->range)},
                            {"description", f->description}};
        if (hasScalarDefault(*f))
            j["default"] = f->integer ? nlohmann::json(int(fieldDefault(*f)))
                                      : nlohmann::json(fieldDefault(*f));
        fields.push_back(std::move(j));
    }
    return {{"quality", std::move(knobs)}, {"fields", std::move(fields)}};
}

std::string fieldTableMarkdown() {
    std::string s =
        "| field | type | default | valid | CLI flag | what |\n|---|---|---|---|---|---|\n";
    for (const FieldRange* f : kFieldRanges) {
        std::string path(f->path);
        if (f == &field::kCoordinate) path = "camera.eye`, `camera.target`, `camera.up";
        s += "| `" + path + "` | " + (f->integer ? "integer" : "number") + " | " +
             (hasScalarDefault(*f) ? floatText(fieldDefault(*f)) : "") + " | " +
             describe(f->range) + " | " +
             (f->flag.empty() ? "" : "`" + std::string(f->flag) + "`") + " | " +
             std::string(f->description) + " |\n";
    }
    for (const auto& k : kQualityKnobs) {
        s += "| `quality." + std::string(k.wire) + "` | " + typeName(k) + " | " +
             describeDefault(k) + " | " + describeValues(k) + " | `" + std::string(k.flag) +
             (k.metavar.empty() ? "" : " " + std::string(k.metavar)) + "` | " +
             std::string(k.description) + " |\n";
    }
    return s;
}

std::string qualityOpenApiYaml(std::string_view indent) {
    std::string s;
    for (const auto& k : kQualityKnobs) {
        s += std::string(indent) + std::string(k.wire) + ": {";
        switch (k.kind()) {
            case QualityKnob::Kind::Bool:
                s += "type: boolean";
                break;
            case QualityKnob::Kind::Enum: {
                // Quoted: YAML 1.1 reads a bare off, on, yes or no as a boolean.
                std::string names;
                for (auto n : k.names)
                    names += (names.empty() ? "'" : ", '") + std::string(n) + "'";
                s += "type: string, enum: [" + names + "]";
                break;
            }
            default:
                s += openApiBounds(typeName(k), k.range);
        }
        std::string d;  // YAML single quotes: ' is written twice
        for (char c : k.description) d += c == '\'' ? std::string("''") : std::string(1, c);
        const std::string def = describeDefault(k);
        s += ", default: " + (k.kind() == QualityKnob::Kind::Enum ? "'" + def + "'" : def) +
             ", description: '" + d + "'}\n";
    }
    return s;
}

std::string openApiProperty(const FieldRange& f) {
    std::string s = "{" + openApiBounds(f.integer ? "integer" : "number", f.range);
    if (hasScalarDefault(f)) s += ", default: " + floatText(fieldDefault(f));
    return s + "}";
}

}  // namespace bodhi::protocol
