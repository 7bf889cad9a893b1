// FrameDesc JSON, patches and WebSocket message envelopes (protocol/Json.cpp, Stream.cpp): any
// input either parses or throws ValidationError, and what parses round-trips through toJson.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "protocol/Json.h"
#include "protocol/Stream.h"

using namespace bodhi::core;
using namespace bodhi::protocol;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const FrameDesc d = parseFrameDesc(text);
        // Canonical JSON is a fixed point: parsing it gives the same desc (same hash).
        const FrameDesc again = parseFrameDesc(toJson(d).dump());
        if (frameDescHash(again) != frameDescHash(d)) std::abort();
    } catch (const ValidationError&) {
    }
    try {
        FrameDesc d;
        const nlohmann::json patch = parseJson(text);
        applyPatch(d, patch);
        validate(d);  // applyPatch only ever leaves a valid desc
    } catch (const ValidationError&) {
    }
    try {
        const ClientMessage m = parseClientMessage(text);
        FrameDesc d;
        applyPatch(d, m.patch);
    } catch (const ValidationError&) {
    }
    return 0;
}
