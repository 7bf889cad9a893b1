#pragma once
// FrameDesc <-> JSON and the stable desc hash: the one place that reads and writes the wire form
// (snake_case names from core/Knobs.h, defaults from core/FrameDesc.h); what it reads is checked by
// core::validate (core/Validate.h, included here). Every layer that accepts a FrameDesc from
// outside (REST, WebSocket, CLI) goes through here.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/FrameDesc.h"
#include "core/Validate.h"

namespace bodhi::protocol {

/// Parses text as JSON; malformed text throws ValidationError with an empty field.
nlohmann::json parseJson(std::string_view text);

/// A complete FrameDesc from JSON: every field optional, defaults from FrameDesc.h.
core::FrameDesc frameDescFromJson(const nlohmann::json& j);
core::FrameDesc parseFrameDesc(std::string_view text);

/// Applies a partial FrameDesc JSON onto `desc`. All or nothing: on ValidationError `desc` is
/// unchanged. Objects merge field by field ("camera": {"fov_deg": 30} keeps the eye); arrays and
/// scalars replace; "camera": null returns to the scene's own framing camera; "quality": "auto"
/// turns quality=auto on (knobs back to defaults) and a "quality" object turns it off.
void applyPatch(core::FrameDesc& desc, const nlohmann::json& patch);

/// The full desc, every field present (the canonical form: hashing and GET use it). An auto desc
/// writes "quality": "auto" in place of the knobs.
nlohmann::json toJson(const core::FrameDesc& desc);
/// A quality object (wire names, kQualityKnobs) read onto `base`: types only (validate() checks
/// the ranges); throws ValidationError with paths under `path`.
core::Quality qualityFromJson(const nlohmann::json& j, core::Quality base = {},
                              const std::string& path = "quality");
/// The quality object alone, every knob present (wire names).
nlohmann::json qualityToJson(const core::Quality& quality);

/// 64-bit FNV-1a of the canonical JSON: stable across runs and builds with the same schema, so it
/// can serve as an HTTP ETag and a cache key. For an auto desc the (applied) knobs are hashed too,
/// so the key changes with the quality=auto table, and never equals a non-auto desc's.
std::uint64_t frameDescHash(const core::FrameDesc& desc);
/// The hash as 16 lowercase hex digits.
std::string frameDescHashHex(const core::FrameDesc& desc);

std::string_view formatName(core::ImageFormat f);
/// "auto", "compute" or "hardware".
std::string_view rasterName(core::Raster r);
/// MIME type of an encoded image of this format.
std::string_view formatMime(core::ImageFormat f);

}  // namespace bodhi::protocol
