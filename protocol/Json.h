#pragma once
// FrameDesc <-> JSON, validation and the stable desc hash: the one place that knows the wire names
// (snake_case), the defaults (FrameDesc.h) and the valid ranges. Every layer that accepts a
// FrameDesc from outside (REST, WebSocket, CLI) goes through here.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "protocol/FrameDesc.h"

namespace bodhi::protocol {

/// Thrown for any input that is not a valid FrameDesc (or client message). `field` is a JSON path
/// such as "camera.fov_deg" or "stages[2]"; empty when the problem is the document itself.
struct ValidationError : std::runtime_error {
    enum class Kind : std::uint8_t {
        Invalid,      ///< malformed, wrong type, out of range, unknown field -> HTTP 400
        UnknownStage  ///< a well-formed stage name that does not exist -> HTTP 404
    };
    ValidationError(std::string fieldPath, const std::string& message, Kind k = Kind::Invalid)
        : std::runtime_error(message), field(std::move(fieldPath)), kind(k) {}
    std::string field;
    Kind kind;
};

/// Range checks on a FrameDesc however it was built (JSON, CLI flags, code). Throws ValidationError
/// naming the first offending field by its JSON path.
void validate(const FrameDesc& desc);

/// Whether `name` may name a scene or a sky: 1 to 128 letters, digits, '_', '-' and '.', no "..".
/// A scene file whose stem is not one is not served (it could not be asked for).
bool isValidName(std::string_view name);

/// Parses text as JSON; malformed text throws ValidationError with an empty field.
nlohmann::json parseJson(std::string_view text);

/// A complete FrameDesc from JSON: every field optional, defaults from FrameDesc.h.
FrameDesc frameDescFromJson(const nlohmann::json& j);
FrameDesc parseFrameDesc(std::string_view text);

/// Applies a partial FrameDesc JSON onto `desc`. All or nothing: on ValidationError `desc` is
/// unchanged. Objects merge field by field ("camera": {"fov_deg": 30} keeps the eye); arrays and
/// scalars replace; "camera": null returns to the scene's own framing camera; "quality": "auto"
/// turns quality=auto on (knobs back to defaults) and a "quality" object turns it off.
void applyPatch(FrameDesc& desc, const nlohmann::json& patch);

/// The full desc, every field present (the canonical form: hashing and GET use it). An auto desc
/// writes "quality": "auto" in place of the knobs.
nlohmann::json toJson(const FrameDesc& desc);
/// A quality object (wire names, kQualityKnobs) read onto `base`: types only (validate() checks
/// the ranges); throws ValidationError with paths under `path`.
Quality qualityFromJson(const nlohmann::json& j, Quality base = {}, const std::string& path = "quality");
/// The quality object alone, every knob present (wire names).
nlohmann::json qualityToJson(const Quality& quality);

/// 64-bit FNV-1a of the canonical JSON: stable across runs and builds with the same schema, so it
/// can serve as an HTTP ETag and a cache key. For an auto desc the (applied) knobs are hashed too,
/// so the key changes with the quality=auto table, and never equals a non-auto desc's.
std::uint64_t frameDescHash(const FrameDesc& desc);
/// The hash as 16 lowercase hex digits.
std::string frameDescHashHex(const FrameDesc& desc);

std::string_view formatName(ImageFormat f);
/// "auto", "compute" or "hardware".
std::string_view rasterName(Raster r);
/// MIME type of an encoded image of this format.
std::string_view formatMime(ImageFormat f);

}  // namespace bodhi::protocol
