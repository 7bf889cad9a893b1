#pragma once
// Encoders for what leaves the process (JPEG through TurboJPEG, PNG through stb_image_write, EXR
// through OpenEXR) and decoders the tests use to check it. No GL, no HTTP.
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "codec/JpegStream.h"

namespace bodhi::codec {

struct CodecError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// RGBA8 rows top to bottom -> baseline JPEG, 4:2:0 or 4:4:4. Thread-safe (one TurboJPEG handle
/// a thread).
std::vector<std::uint8_t> encodeJpeg(std::span<const std::uint8_t> rgba, int width, int height,
                                     int quality, jpeg::Chroma chroma = jpeg::Chroma::Sub420);
/// The same into this thread's reused buffer: the view stays valid until the thread's next
/// encodeJpegView(). No allocation once the buffer has grown to the largest frame.
std::span<const std::uint8_t> encodeJpegView(std::span<const std::uint8_t> rgba, int width,
                                             int height, int quality,
                                             jpeg::Chroma chroma = jpeg::Chroma::Sub420);
/// RGBA8 rows top to bottom -> PNG (RGBA).
std::vector<std::uint8_t> encodePng(std::span<const std::uint8_t> rgba, int width, int height);
/// Linear float RGBA rows top to bottom -> OpenEXR (half channels would lose data: stored as FLOAT,
/// ZIP compressed).
/// `originX`, `originY`: where the data window starts (a crop of a larger image; OpenEXR allows
/// +-INT_MAX / 2); readers place the pixels from there.
std::vector<std::uint8_t> encodeExr(std::span<const float> rgba, int width, int height,
                                    int originX = 0, int originY = 0);

struct DecodedImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba8;  ///< for JPEG/PNG
    std::vector<float> rgba32f;       ///< for EXR
};
/// Decoders refuse (CodecError) images with a side outside [1, kMaxDecodeSide] or more than
/// kMaxDecodePixels pixels before allocating: a 30-byte header must not ask for gigabytes.
inline constexpr int kMaxDecodeSide = 16384;
inline constexpr std::int64_t kMaxDecodePixels = std::int64_t(8192) * 8192;
/// Any libjpeg warning (corrupt data, a missing restart marker, extraneous bytes) is an error too,
/// so a test can tell a valid stream from one the decoder merely survived.
DecodedImage decodeJpeg(std::span<const std::uint8_t> bytes);
DecodedImage decodePng(std::span<const std::uint8_t> bytes);
DecodedImage decodeExr(std::span<const std::uint8_t> bytes);

void writeFile(const std::string& path, std::span<const std::uint8_t> bytes);
std::vector<std::uint8_t> readFile(const std::string& path);

}  // namespace bodhi::codec
