#include "codec/JpegStream.h"

#include <algorithm>

namespace bodhi::codec::jpeg {
namespace {

// ITU-T T.81 Annex K, tables K.1 and K.2 (natural order).
constexpr std::array<std::uint8_t, 64> kLumaBase = {
    16, 11, 10, 16, 24,  40,  51,  61,  12, 12, 14, 19, 26,  58,  60,  55,
    14, 13, 16, 24, 40,  57,  69,  56,  14, 17, 22, 29, 51,  87,  80,  62,
    18, 22, 37, 56, 68,  109, 103, 77,  24, 35, 55, 64, 81,  104, 113, 92,
    49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99};
constexpr std::array<std::uint8_t, 64> kChromaBase = {
    17, 18, 24, 47, 99, 99, 99, 99, 18, 21, 26, 66, 99, 99, 99, 99, 24, 26, 56, 99, 99, 99,
    99, 99, 47, 66, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99,
    99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99};

std::array<std::uint16_t, 64> scaled(const std::array<std::uint8_t, 64>& base, int quality) {
    const int q = std::clamp(quality, 1, 100);
    const int scale = q < 50 ? 5000 / q : 200 - 2 * q;
    std::array<std::uint16_t, 64> out{};
    for (std::size_t i = 0; i < 64; ++i)
        out[i] = static_cast<std::uint16_t>(std::clamp((base[i] * scale + 50) / 100, 1, 255));
    return out;
}

void put16(std::vector<std::uint8_t>& o, int v) {
    o.push_back(static_cast<std::uint8_t>(v >> 8));
    o.push_back(static_cast<std::uint8_t>(v));
}

void marker(std::vector<std::uint8_t>& o, std::uint8_t m, int length) {
    o.push_back(0xFF);
    o.push_back(m);
    put16(o, length);
}

}  // namespace

const std::array<std::uint8_t, 64> kZigZag = {
    0,  1,  8,  16, 9,  2,  3,  10, 17, 24, 32, 25, 18, 11, 4,  5,  12, 19, 26, 33, 40, 48,
    41, 34, 27, 20, 13, 6,  7,  14, 21, 28, 35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23,
    30, 37, 44, 51, 58, 59, 52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63};

std::array<std::uint16_t, 64> lumaQuant(int quality) {
    return scaled(kLumaBase, quality);
}
std::array<std::uint16_t, 64> chromaQuant(int quality) {
    return scaled(kChromaBase, quality);
}

// Annex K.3, tables K.3 to K.6.
const HuffmanSpec& dcLumaSpec() {
    static const HuffmanSpec s{{0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0},
                               {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}};
    return s;
}

const HuffmanSpec& dcChromaSpec() {
    static const HuffmanSpec s{{0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0},
                               {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}};
    return s;
}

const HuffmanSpec& acLumaSpec() {
    static const HuffmanSpec s{
        {0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d},
        {0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61,
         0x07, 0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52,
         0xd1, 0xf0, 0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25,
         0x26, 0x27, 0x28, 0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45,
         0x46, 0x47, 0x48, 0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64,
         0x65, 0x66, 0x67, 0x68, 0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83,
         0x84, 0x85, 0x86, 0x87, 0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99,
         0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6,
         0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3,
         0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8,
         0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8, 0xf9, 0xfa}};
    return s;
}

const HuffmanSpec& acChromaSpec() {
    static const HuffmanSpec s{
        {0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77},
        {0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61,
         0x71, 0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33,
         0x52, 0xf0, 0x15, 0x62, 0x72, 0xd1, 0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18,
         0x19, 0x1a, 0x26, 0x27, 0x28, 0x29, 0x2a, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44,
         0x45, 0x46, 0x47, 0x48, 0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63,
         0x64, 0x65, 0x66, 0x67, 0x68, 0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a,
         0x82, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97,
         0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4,
         0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca,
         0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7,
         0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8, 0xf9, 0xfa}};
    return s;
}

std::array<std::uint32_t, 256> huffmanCodes(const HuffmanSpec& spec) {
    // T.81 Annex C: codes of one length are consecutive; each longer length doubles the code.
    std::array<std::uint32_t, 256> out{};
    std::uint32_t code = 0;
    std::size_t k = 0;
    for (std::uint32_t len = 1; len <= 16; ++len) {
        for (int i = 0; i < spec.counts[len - 1] && k < spec.symbols.size(); ++i, ++k)
            out[spec.symbols[k]] = (len << 16) | code++;
        code <<= 1;
    }
    return out;
}

void writeHeader(std::vector<std::uint8_t>& o, int width, int height, int quality,
                 int restartMcus, Chroma chroma) {
    o.clear();
    o.push_back(0xFF);
    o.push_back(0xD8);  // SOI
    // APP0 JFIF 1.01, no density, no thumbnail.
    marker(o, 0xE0, 16);
    for (std::uint8_t c : {'J', 'F', 'I', 'F', '\0'}) o.push_back(c);
    for (std::uint8_t c : {1, 1, 0, 0, 1, 0, 1, 0, 0}) o.push_back(c);
    // DQT: both 8-bit tables, zig-zag order.
    const auto lq = lumaQuant(quality), cq = chromaQuant(quality);
    marker(o, 0xDB, 2 + 2 * 65);
    for (int t = 0; t < 2; ++t) {
        o.push_back(static_cast<std::uint8_t>(t));
        const auto& q = t == 0 ? lq : cq;
        for (std::size_t k = 0; k < 64; ++k) o.push_back(static_cast<std::uint8_t>(q[kZigZag[k]]));
    }
    // SOF0: 8-bit, 3 components; Y 2x2 (4:2:0) or 1x1 (4:4:4) on table 0, Cb and Cr 1x1 on
    // table 1.
    marker(o, 0xC0, 8 + 3 * 3);
    o.push_back(8);
    put16(o, height);
    put16(o, width);
    o.push_back(3);
    const std::uint8_t ySampling = chroma == Chroma::Full444 ? 0x11 : 0x22;
    for (std::uint8_t c : {std::uint8_t(1), ySampling, std::uint8_t(0), std::uint8_t(2),
                           std::uint8_t(0x11), std::uint8_t(1), std::uint8_t(3),
                           std::uint8_t(0x11), std::uint8_t(1)})
        o.push_back(c);
    // DHT: DC and AC for luma (0) and chroma (1).
    const std::pair<int, const HuffmanSpec*> tables[] = {{0x00, &dcLumaSpec()},
                                                         {0x10, &acLumaSpec()},
                                                         {0x01, &dcChromaSpec()},
                                                         {0x11, &acChromaSpec()}};
    for (const auto& [id, spec] : tables) {
        marker(o, 0xC4, 2 + 1 + 16 + static_cast<int>(spec->symbols.size()));
        o.push_back(static_cast<std::uint8_t>(id));
        o.insert(o.end(), spec->counts.begin(), spec->counts.end());
        o.insert(o.end(), spec->symbols.begin(), spec->symbols.end());
    }
    if (restartMcus > 0) {
        marker(o, 0xDD, 4);
        put16(o, restartMcus);
    }
    // SOS: all three components, full spectral range, no successive approximation.
    marker(o, 0xDA, 6 + 2 * 3);
    o.push_back(3);
    for (std::uint8_t c : {1, 0x00, 2, 0x11, 3, 0x11}) o.push_back(c);
    o.push_back(0);
    o.push_back(63);
    o.push_back(0);
}

std::vector<std::uint8_t> header(int width, int height, int quality, int restartMcus,
                                 Chroma chroma) {
    std::vector<std::uint8_t> o;
    o.reserve(1024);
    writeHeader(o, width, height, quality, restartMcus, chroma);
    return o;
}

void appendEnd(std::vector<std::uint8_t>& out) {
    out.push_back(0xFF);
    out.push_back(0xD9);
}

}  // namespace bodhi::codec::jpeg
