#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <fstream>
#include <thread>
#include <utility>

#include "codec/ImageCodec.h"

using namespace bodhi::codec;

TEST(Codec, ExrRoundTripOfFloatBufferIsExact) {
    const int w = 37, h = 11;
    std::vector<float> px(std::size_t(w) * h * 4);
    for (std::size_t i = 0; i < px.size(); ++i)
        px[i] = std::ldexp(static_cast<float>(i % 97) - 40.0f, static_cast<int>(i % 23) - 11) +
                1e-7f * i;
    px[5] = 65504.0f * 3.0f;  // beyond fp16: must survive because EXR stores FLOAT
    px[9] = -0.0f;
    auto bytes = encodeExr(px, w, h);
    auto back = decodeExr(bytes);
    ASSERT_EQ(back.width, w);
    ASSERT_EQ(back.height, h);
    ASSERT_EQ(back.rgba32f.size(), px.size());
    for (std::size_t i = 0; i < px.size(); ++i) ASSERT_EQ(back.rgba32f[i], px[i]) << "index " << i;
}

TEST(Codec, ExrWithADataWindowFarFromTheOriginDecodes) {
    // The fuzzer's find: the decoder moved its pointer by -origin * stride, which overflows the
    // address space (undefined behaviour; UBSan aborts) for a wide image whose window starts far
    // from 0. OpenEXR allows origins within +-INT_MAX / 2.
    const int w = 8192, far = INT_MAX / 2 - 16;
    std::vector<float> px(std::size_t(w) * 2 * 4);
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = 0.25f * static_cast<float>(i % 1000);
    for (const auto& [x, y] : {std::pair(0, far), std::pair(-far, -far), std::pair(far - w, 3)}) {
        const auto back = decodeExr(encodeExr(px, w, 2, x, y));
        ASSERT_EQ(back.width, w);
        ASSERT_EQ(back.height, 2);
        EXPECT_EQ(back.rgba32f, px) << x << "," << y;
    }
}

TEST(Codec, PngRoundTripIsLossless) {
    const int w = 13, h = 7;
    std::vector<std::uint8_t> px(std::size_t(w) * h * 4);
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<std::uint8_t>(i * 31u);
    auto back = decodePng(encodePng(px, w, h));
    ASSERT_EQ(back.width, w);
    EXPECT_EQ(back.rgba8, px);
}

TEST(Codec, JpegDecodesToSameSizeAndCloseColour) {
    const int w = 64, h = 32;
    std::vector<std::uint8_t> px(std::size_t(w) * h * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            auto* p = &px[(std::size_t(y) * w + x) * 4];
            p[0] = static_cast<std::uint8_t>(x * 4);
            p[1] = static_cast<std::uint8_t>(y * 8);
            p[2] = 128;
            p[3] = 255;
        }
    auto back = decodeJpeg(encodeJpeg(px, w, h, 95));
    ASSERT_EQ(back.width, w);
    ASSERT_EQ(back.height, h);
    double err = 0;
    for (std::size_t i = 0; i < px.size(); i += 4)
        for (int c = 0; c < 3; ++c) err += std::abs(int(back.rgba8[i + c]) - int(px[i + c]));
    EXPECT_LT(err / (w * h * 3), 3.0);
}

TEST(Codec, ThePngDecoderRefusesOtherFormatsStbWouldRead) {
    // A PNM header the fuzzer found: stb_image took it as PNM and crashed reading it.
    const std::string pnm = "P576 05266 052675";
    const std::vector<std::uint8_t> bytes(pnm.begin(), pnm.end());
    EXPECT_THROW(decodePng(bytes), CodecError);
    const std::vector<std::uint8_t> bmp = {'B', 'M', 0x46, 0, 0, 0, 0, 0, 0, 0, 0x36, 0, 0, 0};
    EXPECT_THROW(decodePng(bmp), CodecError);
}

namespace {
std::size_t residentBytes() {
    std::ifstream statm("/proc/self/statm");
    std::size_t pages = 0, resident = 0;
    statm >> pages >> resident;
    return resident * 4096;
}
}  // namespace

TEST(Codec, AJpegEncodeMakesOnlyTheBytesItWritesResident) {
    // TurboJPEG is given its worst-case output buffer (4096x4096 at 4:4:4: 100 MB). A buffer
    // zero-filled on allocation stayed resident in every encode thread that once served a large
    // frame; uninitialised, only the pages the encoder writes become memory.
    const int side = 4096;
    std::vector<std::uint8_t> px(std::size_t(side) * side * 4, 128);
    std::size_t grew = 0, bytes = 0;
    std::thread([&] {  // a fresh thread: its buffer is allocated here
        const std::size_t before = residentBytes();
        bytes = encodeJpegView(px, side, side, 85, jpeg::Chroma::Full444).size();
        grew = residentBytes() - std::min(before, residentBytes());
    }).join();
    EXPECT_GT(bytes, 0u);
    EXPECT_LT(grew, std::size_t(40) << 20) << "resident growth " << (grew >> 20) << " MiB";
}

TEST(Codec, MismatchedBufferIsRejected) {
    std::vector<std::uint8_t> px(10);
    EXPECT_THROW(encodeJpeg(px, 4, 4, 80), CodecError);
    EXPECT_THROW(decodeJpeg(px), CodecError);
}
