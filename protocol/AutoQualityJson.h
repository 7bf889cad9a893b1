#pragma once
// The quality=auto table's file (core/AutoQualityTable.h holds the table and its lookup rule):
// an array of choices (or one choice object), each
//   {"scene": "default", "target": "asked", "width": 640, "height": 360,
//    "quality": {"shadow_map_size": 1024, ...}, "jpeg_quality": 95, "resolution_scale": 1.0,
//    "met_all": true, ...}
// (other keys are ignored). width x height is the frame size the choice was measured at. An
// entry without width and height (a table from before they were written) counts as measured at
// core::kUnsizedEntryWidth x core::kUnsizedEntryHeight, the size `bodhi quality` sweeps by
// default and every such table was measured at; width without height (or the reverse) is
// refused. Each entry is held to the ranges of any client's desc (core::validate).
#include <string>

#include <nlohmann/json.hpp>

#include "core/AutoQualityTable.h"

namespace bodhi::protocol {

/// Reads `path`. Never throws: a missing or bad file gives a table whose error() says why.
core::AutoQualityTable loadAutoQualityTable(const std::string& path);
/// Parses the document; throws std::runtime_error on a bad one.
core::AutoQualityTable autoQualityTableFromJson(const nlohmann::json& doc, std::string source);

}  // namespace bodhi::protocol
