// The PNG decoder (codec/ImageCodec.cpp): any bytes decode or throw CodecError, within the
// decoder's size limits.
#include <cstdlib>
#include <exception>

#include "codec/ImageCodec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const auto img = bodhi::codec::decodePng({data, size});
        if (img.width < 1 || img.height < 1 ||
            std::int64_t(img.width) * img.height > bodhi::codec::kMaxDecodePixels)
            std::abort();
    } catch (const bodhi::codec::CodecError&) {
    }
    return 0;
}
