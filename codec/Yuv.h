#pragma once
// Y'CbCr 4:2:0 (NV12) as the video encoders take it: BT.709 coefficients, limited ("TV") range,
// from sRGB-encoded R'G'B'. Each 2x2 block shares one Cb/Cr pair, the average of its four
// pixels' R'G'B' (gamma-space averaging, as every video pipeline does). The GPU pass
// (renderer/video/Nv12Pass) takes its coefficients from here, so both paths convert alike.
#include <cstddef>
#include <cstdint>
#include <span>

namespace bodhi::codec::yuv {

/// BT.709 luma weights.
inline constexpr float kKr = 0.2126f;
inline constexpr float kKb = 0.0722f;
inline constexpr float kKg = 1.0f - kKr - kKb;
/// Limited range: Y' in [16, 235], Cb and Cr in [16, 240].
inline constexpr float kLumaOffset = 16.0f;
inline constexpr float kLumaScale = 219.0f;
inline constexpr float kChromaOffset = 128.0f;
inline constexpr float kChromaScale = 224.0f;

/// One frame's NV12 planes in one buffer: a luma plane of `height` rows of `stride` bytes, then an
/// interleaved CbCr plane of height / 2 rows of `stride` bytes (width / 2 pairs used per row).
/// The stride is the width rounded up to 4 bytes, so a GPU writes whole 32-bit words; width and
/// height must be even (4:2:0 has no half blocks).
struct Nv12Layout {
    int width = 0;
    int height = 0;
    int stride = 0;
    static Nv12Layout of(int width, int height) { return {width, height, (width + 3) & ~3}; }
    std::size_t lumaBytes() const { return std::size_t(stride) * std::size_t(height); }
    std::size_t bytes() const { return lumaBytes() + lumaBytes() / 2; }
};

/// Whether a frame of this size can be carried as 4:2:0 (both sides even and positive).
constexpr bool fits420(int width, int height) {
    return width > 0 && height > 0 && width % 2 == 0 && height % 2 == 0;
}

/// RGBA8 (sRGB-encoded, rows top to bottom) -> NV12 in `out` (at least layout.bytes()). Alpha is
/// ignored. The padding bytes of each row repeat the row's last pixel.
void rgbaToNv12(std::span<const std::uint8_t> rgba, const Nv12Layout& layout,
                std::span<std::uint8_t> out);

/// The inverse, for tests and measurements: NV12 planes (separate pointers and strides, as
/// decoders hand them out) -> RGBA8 with alpha 255, chroma upsampled bilinearly from the block
/// centres rgbaToNv12 puts it at (as a display upsamples it, not repeated per block).
void nv12ToRgba(const std::uint8_t* luma, int lumaStride, const std::uint8_t* chroma,
                int chromaStride, int width, int height, std::span<std::uint8_t> rgba);

}  // namespace bodhi::codec::yuv
