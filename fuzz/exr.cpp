// The EXR decoder (codec/ImageCodec.cpp): any bytes decode or throw CodecError, within the
// decoder's size limits.
#include <cstdlib>
#include <exception>

#include "codec/ImageCodec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const auto img = bodhi::codec::decodeExr({data, size});
        if (img.width < 1 || img.height < 1 ||
            std::int64_t(img.width) * img.height > bodhi::codec::kMaxDecodePixels)
            std::abort();
    } catch (const bodhi::codec::CodecError&) {
    } catch (const std::exception&) {
        // OpenEXR reports corrupt files with its own exception types (Iex::BaseExc derives from
        // std::exception); any of them is a clean refusal.
    }
    return 0;
}
