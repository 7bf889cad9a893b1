#pragma once
// The parts of a baseline JPEG stream that do not depend on the pixels: the Annex K quantisation
// tables scaled by quality exactly as libjpeg's jpeg_set_quality does, the Annex K Huffman tables
// and their canonical codes, and the header (SOI, JFIF, DQT, SOF0, DHT, DRI, SOS) of a 4:2:0 or
// 4:4:4 YCbCr image coded with restart intervals. The GPU encoder (renderer/jpeg/) codes the entropy
// segments with these same tables; the header is written here on the CPU. No GL, no libjpeg.
#include <array>
#include <cstdint>
#include <vector>

namespace bodhi::codec::jpeg {

/// Chroma sampling: Cb and Cr at half the resolution each way (4:2:0, a 16x16 MCU of four luma
/// blocks and one of each chroma) or at full resolution (4:4:4, an 8x8 MCU of three blocks:
/// sharper colour edges for about a fifth more bytes).
enum class Chroma : std::uint8_t { Sub420, Full444 };
/// MCU side in pixels and 8x8 blocks an MCU holds.
constexpr int mcuSide(Chroma c) { return c == Chroma::Full444 ? 8 : 16; }
constexpr int mcuBlocks(Chroma c) { return c == Chroma::Full444 ? 3 : 6; }

/// Zig-zag position k -> natural (row-major) index in the 8x8 block.
extern const std::array<std::uint8_t, 64> kZigZag;

/// Quantisation divisors in natural order for quality [1, 100] (clamped), libjpeg's scaling
/// (5000/q below 50, 200-2q above) with baseline's 8-bit limit of 255.
std::array<std::uint16_t, 64> lumaQuant(int quality);
std::array<std::uint16_t, 64> chromaQuant(int quality);

/// A Huffman table as stored in DHT: code counts per length 1..16 and the symbols in order.
struct HuffmanSpec {
    std::array<std::uint8_t, 16> counts;
    std::vector<std::uint8_t> symbols;
};
const HuffmanSpec& dcLumaSpec();
const HuffmanSpec& dcChromaSpec();
const HuffmanSpec& acLumaSpec();
const HuffmanSpec& acChromaSpec();

/// Canonical code of each symbol 0..255 of a spec: (length << 16) | code; 0 for unused symbols.
std::array<std::uint32_t, 256> huffmanCodes(const HuffmanSpec& spec);

/// Header of a baseline, three-component JFIF stream sampled as `chroma` with a restart interval
/// of `restartMcus` MCUs (0: none). The entropy-coded data follows it; then appendEnd().
std::vector<std::uint8_t> header(int width, int height, int quality, int restartMcus,
                                 Chroma chroma = Chroma::Sub420);
/// Appends the header to `out` (cleared first) without allocating when `out` has room.
void writeHeader(std::vector<std::uint8_t>& out, int width, int height, int quality,
                 int restartMcus, Chroma chroma = Chroma::Sub420);
/// Appends EOI.
void appendEnd(std::vector<std::uint8_t>& out);

/// Upper bound of the entropy-coded bytes of one MCU including byte stuffing: each block at most
/// 11+11 bits of DC and 63 x (16+10) bits of AC, every byte possibly stuffed.
constexpr int maxMcuBytes(Chroma c) {
    return mcuBlocks(c) * 2 * ((11 + 11 + 63 * (16 + 10) + 7) / 8);
}

}  // namespace bodhi::codec::jpeg
