#pragma once
// The knob table (core/Knobs.h) in its wire forms: a knob's JSON value, GET /api/v1/schema, the
// field table of PROTOCOL.md and the quality schema of openapi.yaml, all generated from the table
// (tests/protocol/SchemaTest.cpp checks both docs, BODHI_BLESS=1 rewrites them).
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "core/Knobs.h"

namespace bodhi::protocol {

/// The knob's value as its wire form (number, bool or enum name).
nlohmann::json knobToJson(const core::QualityKnob& k, const core::Quality& q);

/// GET /api/v1/schema: every knob (name, type, default, min/max or values, description) and
/// every field range, so clients take them from the server instead of keeping a copy.
nlohmann::json schemaJson();

/// The markdown table of the fields and knobs in PROTOCOL.md, and the quality schema in
/// openapi.yaml.
std::string fieldTableMarkdown();
std::string qualityOpenApiYaml(std::string_view indent);
/// A field's OpenAPI property: "{type: number, exclusiveMinimum: true, minimum: 0, ...}".
std::string openApiProperty(const core::FieldRange& f);

}  // namespace bodhi::protocol
