#pragma once
// What a valid FrameDesc is: the ranges of core/Knobs.h and the rules between fields (far past
// near, supersampled size within the largest image side, ...), checked on a desc however it was
// built (JSON, CLI flags, code, a quality=auto table). protocol/Json.h reads the wire form and
// checks it here.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/FrameDesc.h"

namespace bodhi::core {

/// Thrown for any input that is not a valid FrameDesc (or client message). `field` is the path
/// of the field as the knob table and the JSON form name it, such as "camera.fov_deg" or
/// "stages[2]"; empty when the problem is the document itself.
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

}  // namespace bodhi::core
