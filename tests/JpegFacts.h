#pragma once
// Test helper: what a JPEG stream's header says, read without decoding it.
#include <cstdint>
#include <span>

namespace bodhi::test {

/// What a JPEG's header says: its first luma quantiser (which quality scaled the tables) and
/// SOF0's luma sampling factors (0x22: 4:2:0, 0x11: 4:4:4); -1 where the marker is missing.
struct JpegFacts {
    int lumaQuant0 = -1;
    int lumaSampling = -1;
};
inline JpegFacts jpegFacts(std::span<const std::uint8_t> j) {
    JpegFacts f;
    for (std::size_t i = 2; i + 4 <= j.size() && j[i] == 0xFF;) {
        const std::uint8_t m = j[i + 1];
        const std::size_t len = std::size_t(j[i + 2]) << 8 | j[i + 3];
        const std::size_t body = i + 4;
        if (m == 0xDA || len < 2 || body + len - 2 > j.size()) break;  // SOS: tables come before
        if (m == 0xDB && len >= 67 && (j[body] & 0x0F) == 0) f.lumaQuant0 = j[body + 1];
        if (m == 0xC0 && len >= 11) f.lumaSampling = j[body + 7];  // P Y X Nf, then C HV Tq
        i = body + len - 2;
    }
    return f;
}

}  // namespace bodhi::test
