#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <optional>
#include <string>

#include "accuracy/Metrics.h"
#include "codec/ImageCodec.h"
#include "codec/Video.h"
#include "codec/Yuv.h"
#include "tests/codec/H264Bits.h"

using namespace bodhi::codec;
using bodhi::test::ppsCabac;

namespace {

/// A frame with what rendered frames have: smooth gradients, hard edges, fine texture, and a
/// shape that moves with `t` (so P-frames have real motion to code). `grain` adds per-pixel
/// noise, new every frame, which costs bits at any quality.
std::vector<std::uint8_t> testFrame(int w, int h, int t, int grain = 0) {
    std::vector<std::uint8_t> px(std::size_t(w) * h * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = &px[(std::size_t(y) * w + x) * 4];
            const int u = x + 2 * t;  // the whole view pans two pixels a frame
            const bool disc = (x - 40 - 3 * t) * (x - 40 - 3 * t) + (y - h / 2) * (y - h / 2) < 300;
            const int tex = ((u / 4 + y / 4) % 2) * 40;
            p[0] = disc ? 230 : std::uint8_t(std::clamp(u * 255 / (w + 60), 0, 255));
            p[1] = disc ? 60 : std::uint8_t(std::clamp(y * 255 / h - tex / 2, 0, 255));
            p[2] = disc ? 40 : std::uint8_t(std::clamp(120 + tex, 0, 255));
            if (grain > 0) {
                const std::uint32_t n = (std::uint32_t(x) * 73856093u) ^
                                        (std::uint32_t(y) * 19349663u) ^
                                        (std::uint32_t(t) * 83492791u);
                const int g = int((n * 2654435761u) >> 27) - 16;  // [-16, 15]
                for (int c = 0; c < 3; ++c)
                    p[c] = std::uint8_t(std::clamp(p[c] + g * grain / 16, 0, 255));
            }
            p[3] = 255;
        }
    return px;
}

bodhi::accuracy::Image luma(const std::vector<std::uint8_t>& rgba, int w, int h) {
    bodhi::accuracy::Image img(w, h, 1);
    for (std::size_t i = 0; i < img.pixels(); ++i)
        img.data[i] =
            (0.2126f * rgba[i * 4] + 0.7152f * rgba[i * 4 + 1] + 0.0722f * rgba[i * 4 + 2]) /
            255.0f;
    return img;
}

std::vector<std::uint8_t> nv12Of(const std::vector<std::uint8_t>& rgba, int w, int h) {
    const auto layout = yuv::Nv12Layout::of(w, h);
    std::vector<std::uint8_t> out(layout.bytes());
    yuv::rgbaToNv12(rgba, layout, out);
    return out;
}

}  // namespace

TEST(Yuv, Bt709LimitedRangeOfPrimariesAndGreys) {
    struct Case {
        std::uint8_t r, g, b;
        int y, cb, cr;
    };
    // Y' = 16 + 219 (0.2126 R' + 0.7152 G' + 0.0722 B'); Cb, Cr = 128 + 224 (B'-Y') / 1.8556,
    // (R'-Y') / 1.5748 (ITU-R BT.709-6, limited range).
    for (const Case c : {Case{0, 0, 0, 16, 128, 128}, Case{255, 255, 255, 235, 128, 128},
                         Case{255, 0, 0, 63, 102, 240}, Case{0, 255, 0, 173, 42, 26},
                         Case{0, 0, 255, 32, 240, 118}}) {
        std::vector<std::uint8_t> rgba(4 * 4 * 2);
        for (std::size_t i = 0; i < rgba.size(); i += 4)
            rgba[i] = c.r, rgba[i + 1] = c.g, rgba[i + 2] = c.b, rgba[i + 3] = 255;
        const auto nv12 = nv12Of(rgba, 4, 2);
        EXPECT_EQ(nv12[0], c.y) << int(c.r) << "," << int(c.g) << "," << int(c.b);
        EXPECT_EQ(nv12[8], c.cb);
        EXPECT_EQ(nv12[9], c.cr);
    }
}

TEST(Yuv, RowsArePaddedToWholeWordsWithTheirLastPixel) {
    const int w = 6, h = 2;  // stride 8
    std::vector<std::uint8_t> rgba(std::size_t(w) * h * 4, 0);
    for (int y = 0; y < h; ++y) rgba[(std::size_t(y) * w + w - 1) * 4 + 1] = 255;  // last: green
    const auto layout = yuv::Nv12Layout::of(w, h);
    ASSERT_EQ(layout.stride, 8);
    const auto nv12 = nv12Of(rgba, w, h);
    EXPECT_EQ(nv12[6], nv12[5]);
    EXPECT_EQ(nv12[7], nv12[5]);
    EXPECT_NE(nv12[5], nv12[0]);
}

TEST(Yuv, RoundTripUpsamplesChromaBetweenBlockCentres) {
    // Colour ramps of 8 and 4 codes a pixel: the 2x2 blocks' chroma, upsampled bilinearly between
    // their centres, comes back within rounding away from the edges (where there is no
    // neighbour to interpolate towards). Chroma repeated over each block misses by 6 codes.
    const int w = 32, h = 64;
    std::vector<std::uint8_t> rgba(std::size_t(w) * h * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = &rgba[(std::size_t(y) * w + x) * 4];
            p[0] = std::uint8_t(x * 8);
            p[1] = std::uint8_t(y * 4);
            p[2] = std::uint8_t(200 - x * 4);
            p[3] = 255;
        }
    const auto layout = yuv::Nv12Layout::of(w, h);
    const auto nv12 = nv12Of(rgba, w, h);
    std::vector<std::uint8_t> back(rgba.size());
    yuv::nv12ToRgba(nv12.data(), layout.stride, nv12.data() + layout.lumaBytes(), layout.stride, w,
                    h, back);
    int worst = 0;
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const std::size_t i = (std::size_t(y) * w + x) * 4 + c;
                worst = std::max(worst, std::abs(rgba[i] - back[i]));
            }
    EXPECT_LE(worst, 2);  // 8-bit limited range quantises to ~1.16 codes per level
}

TEST(Video, EncoderChoiceNamesAnEncoderAndWhy) {
    const auto& c = video::encoderChoice();
    ASSERT_FALSE(c.name.empty()) << c.note;
    EXPECT_FALSE(c.note.empty());
    if (!c.hardware) {
        EXPECT_EQ(c.name, "libx264");
    }
}

TEST(Video, EveryAccessUnitDecodesTheFirstIsAnIdrAndTheFramesMatch) {
    const int w = 160, h = 96, frames = 30;
    video::EncoderConfig cfg;
    cfg.width = w;
    cfg.height = h;
    cfg.bitrateKbps = 2000;
    cfg.preset = "veryfast";
    video::Encoder enc(cfg);
    video::Decoder dec;
    double worstSsim = 1.0;
    for (int t = 0; t < frames; ++t) {
        const auto rgba = testFrame(w, h, t);
        const bool forceKey = t == 17;
        const auto au = enc.encode(nv12Of(rgba, w, h), forceKey);
        ASSERT_FALSE(au.bytes.empty()) << "frame " << t << ": one frame in must give one out";
        EXPECT_EQ(au.key, t == 0 || forceKey) << "frame " << t;
        EXPECT_EQ(video::containsIdr(au.bytes), au.key) << "frame " << t;
        const auto pic = dec.decode(au.bytes);
        ASSERT_TRUE(pic.has_value()) << "frame " << t << " gave no picture (decoder delay)";
        ASSERT_EQ(pic->width, w);
        ASSERT_EQ(pic->height, h);
        worstSsim =
            std::min(worstSsim, bodhi::accuracy::ssim(luma(rgba, w, h), luma(pic->rgba8, w, h)));
    }
    EXPECT_GE(worstSsim, 0.95);
}

TEST(Video, AStreamJoinedAtAForcedKeyFrameDecodesFromThere) {
    const int w = 96, h = 64;
    video::EncoderConfig cfg;
    cfg.width = w;
    cfg.height = h;
    video::Encoder enc(cfg);
    std::vector<video::AccessUnit> aus;
    for (int t = 0; t < 12; ++t)
        aus.push_back(enc.encode(nv12Of(testFrame(w, h, t), w, h), t == 6));
    video::Decoder late;  // a watcher that joined at frame 6
    for (int t = 6; t < 12; ++t) ASSERT_TRUE(late.decode(aus[t].bytes).has_value()) << t;
}

TEST(Video, ALowerBitrateBetweenFramesGivesSmallerFrames) {
    const int w = 320, h = 192;
    video::EncoderConfig cfg;
    cfg.width = w;
    cfg.height = h;
    cfg.bitrateKbps = 6000;
    cfg.crf = 16;  // a quality the high cap allows and the low one does not
    video::Encoder enc(cfg);
    auto average = [&](int from, int to) {
        std::size_t bytes = 0;
        for (int t = from; t < to; ++t)
            bytes += enc.encode(nv12Of(testFrame(w, h, t, 24), w, h), false).bytes.size();
        return double(bytes) / (to - from);
    };
    average(0, 1);  // the IDR
    const double high = average(1, 16);
    enc.setBitrateKbps(300);
    EXPECT_EQ(enc.bitrateKbps(), 300);
    average(16, 24);  // rate control settles
    const double low = average(24, 40);
    EXPECT_LT(low * 2.5, high) << "high " << high << " B, low " << low << " B a frame";
}

TEST(Video, OddSizesAreRefusedByName) {
    video::EncoderConfig cfg;
    cfg.width = 161;
    cfg.height = 96;
    try {
        video::Encoder enc(cfg);
        FAIL() << "an odd width opened";
    } catch (const CodecError& e) {
        EXPECT_NE(std::string(e.what()).find("even"), std::string::npos) << e.what();
    }
}

TEST(Video, CorruptDataIsAnErrorAndTheNextKeyFrameDecodesAgain) {
    video::Decoder dec;
    std::vector<std::uint8_t> junk(4000);
    for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = std::uint8_t(i * 2654435761u >> 13);
    junk[0] = junk[1] = 0, junk[2] = 1, junk[3] = 0x65;  // claims to be an IDR slice
    bool refused = false;
    try {
        refused = !dec.decode(junk).has_value();
    } catch (const CodecError&) {
        refused = true;
    }
    EXPECT_TRUE(refused) << "junk gave a picture";
    // What a client does after a decode error: ask for a key frame, and go on from it.
    video::EncoderConfig cfg;
    cfg.width = 96;
    cfg.height = 64;
    video::Encoder enc(cfg);
    const auto idr = enc.encode(nv12Of(testFrame(96, 64, 0), 96, 64), true);
    const auto pic = dec.decode(idr.bytes);
    ASSERT_TRUE(pic.has_value());
    EXPECT_EQ(pic->width, 96);
}

TEST(Video, X264OptionsAreCheckedWhereGivenAndReachTheStream) {
    EXPECT_EQ(video::x264OptionsError("superfast", ""), "");
    EXPECT_EQ(video::x264OptionsError("superfast", "cabac=0:aq-mode=0"), "");
    EXPECT_NE(video::x264OptionsError("superfast", "nosuch=1").find("nosuch"), std::string::npos);
    EXPECT_NE(video::x264OptionsError("superfast", "ref=many"), "");
    const int w = 160, h = 96;
    for (const char* params : {"", "cabac=0"}) {
        video::EncoderConfig cfg;
        cfg.width = w;
        cfg.height = h;
        cfg.x264Params = params;
        video::Encoder enc(cfg);
        video::Decoder dec;
        const auto au = enc.encode(nv12Of(testFrame(w, h, 0), w, h), true);
        EXPECT_EQ(ppsCabac(au.bytes), std::optional<bool>(*params == '\0')) << params;
        EXPECT_TRUE(dec.decode(au.bytes).has_value()) << params;
        const auto next = enc.encode(nv12Of(testFrame(w, h, 1), w, h), false);
        EXPECT_TRUE(dec.decode(next.bytes).has_value()) << params;
    }
}
