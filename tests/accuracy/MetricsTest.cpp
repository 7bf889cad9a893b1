// Metrics against known answers and against scikit-image (tools/accuracy_expected.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "accuracy/Metrics.h"

namespace bodhi::accuracy {
namespace {

// The closed-form pairs of tools/accuracy_expected.py, built pixel for pixel the same way.
std::pair<Image, Image> grayPair() {
    Image a(32, 24, 1), b(32, 24, 1);
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 32; ++x) {
            double v = 0.5 + 0.4 * std::sin(0.3 * x) * std::cos(0.2 * y);
            a.at(x, y) = float(v);
            b.at(x, y) = float(std::clamp(v + 0.1 * std::sin(1.7 * x + 0.9 * y), 0.0, 1.0));
        }
    return {a, b};
}

std::pair<Image, Image> rgbPair() {
    Image a(28, 20, 3), b(28, 20, 3);
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 28; ++x) {
            double r = x / 27.0, g = y / 19.0, bl = 0.5 + 0.5 * std::sin(0.5 * x + 0.3 * y);
            a.at(x, y, 0) = float(r);
            a.at(x, y, 1) = float(g);
            a.at(x, y, 2) = float(bl);
            b.at(x, y, 0) = float(std::round(r * 8) / 8);
            b.at(x, y, 1) = float(1.0 - g * 0.9);
            b.at(x, y, 2) = float(bl * 0.7 + 0.15);
        }
    return {a, b};
}

TEST(Metrics, SsimOfAnImageWithItselfIsOne) {
    auto [a, b] = rgbPair();
    EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
    EXPECT_NEAR(ssim(b, b), 1.0, 1e-12);
}

TEST(Metrics, IdenticalImagesHaveZeroErrorAndInfinitePsnr) {
    auto [a, b] = grayPair();
    EXPECT_EQ(mae(a, a), 0.0);
    EXPECT_EQ(rmse(a, a), 0.0);
    EXPECT_TRUE(std::isinf(psnr(a, a)));
}

// Expected values: scikit-image 0.19.3 (Debian python3-skimage), structural_similarity with
// gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1 (channel_axis=-1
// for RGB), peak_signal_noise_ratio with data_range=1. Printed by tools/accuracy_expected.py:
//   gray ssim 0.7749189813 psnr 23.0112637475
//   rgb  ssim 0.3472183071 psnr 9.3611555238
TEST(Metrics, SsimAndPsnrMatchScikitImageOnAGrayPair) {
    auto [a, b] = grayPair();
    EXPECT_NEAR(ssim(a, b), 0.7749189813, 1e-6);
    EXPECT_NEAR(psnr(a, b), 23.0112637475, 1e-5);
}

TEST(Metrics, SsimAndPsnrMatchScikitImageOnAnRgbPair) {
    auto [a, b] = rgbPair();
    EXPECT_NEAR(ssim(a, b), 0.3472183071, 1e-6);
    EXPECT_NEAR(psnr(a, b), 9.3611555238, 1e-5);
}

TEST(Metrics, MaeAndRmseOfAConstantOffset) {
    Image a(4, 4, 2, 0.25f), b(4, 4, 2, 0.75f);
    EXPECT_NEAR(mae(a, b), 0.5, 1e-12);
    EXPECT_NEAR(rmse(a, b), 0.5, 1e-12);
    EXPECT_NEAR(psnr(a, b), 10.0 * std::log10(1.0 / 0.25), 1e-9);
}

TEST(Metrics, MaskExcludesPixels) {
    Image a(2, 1, 1, 0.0f), b(2, 1, 1, 0.0f);
    b.at(1, 0) = 1.0f;
    EXPECT_NEAR(mae(a, b), 0.5, 1e-12);
    EXPECT_NEAR(mae(a, b, Mask{1, 0}), 0.0, 1e-12);
}

TEST(Metrics, ShadowMisclassificationCountsBothWays) {
    Image truth(4, 1, 1), est(4, 1, 1);
    // lit/lit, lit/dark (over-darkened), dark/lit (bleeding), dark/dark
    const float t[4] = {1, 1, 0, 0}, e[4] = {0.9f, 0.2f, 0.6f, 0.1f};
    for (int x = 0; x < 4; ++x) truth.at(x, 0) = t[x], est.at(x, 0) = e[x];
    ShadowCounts c = shadowMisclassification(truth, est, 0.5f);
    EXPECT_EQ(c.counted, 4u);
    EXPECT_EQ(c.litButDark, 1u);
    EXPECT_EQ(c.darkButLit, 1u);
    EXPECT_DOUBLE_EQ(c.darkButLitFraction(), 0.25);
    ShadowCounts masked = shadowMisclassification(truth, est, 0.5f, Mask{1, 1, 0, 1});
    EXPECT_EQ(masked.darkButLit, 0u);
}

TEST(Metrics, SsimRejectsImagesSmallerThanItsWindow) {
    Image a(10, 10, 1);
    EXPECT_THROW(ssim(a, a), std::invalid_argument);
}

// A fixed RGB scene with edges, gradients and colour, for the FLIP tests.
Image flipScene(int w, int h) {
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool square = (x / 8 + y / 8) % 2 == 0;
            img.at(x, y, 0) = float(0.5 + 0.4 * std::sin(0.2 * x));
            img.at(x, y, 1) = square ? 0.8f : 0.2f;
            img.at(x, y, 2) = float(y) / float(h - 1);
        }
    return img;
}

// Deterministic noise in [-1, 1] per value (a hash, so the pattern is the same at every amplitude).
float noiseAt(std::size_t i) {
    std::uint32_t v = std::uint32_t(i) * 2654435761u;
    v ^= v >> 15;
    v *= 2246822519u;
    v ^= v >> 13;
    return float(v & 0xffffu) / 32767.5f - 1.0f;
}

TEST(Metrics, FlipOfAnImageWithItselfIsExactlyZero) {
    const Image a = flipScene(48, 32);
    EXPECT_EQ(flip(a, a), 0.0);
    const Image map = flipMap(a, a);
    for (float v : map.data) ASSERT_EQ(v, 0.0f);
}

TEST(Metrics, FlipGrowsWithTheAmplitudeOfAddedNoise) {
    const Image a = flipScene(48, 32);
    double previous = 0.0;
    for (float amplitude : {0.01f, 0.03f, 0.1f, 0.3f}) {
        Image b = a;
        for (std::size_t i = 0; i < b.data.size(); ++i)
            b.data[i] = std::clamp(b.data[i] + amplitude * noiseAt(i), 0.0f, 1.0f);
        const double e = flip(a, b);
        EXPECT_GT(e, previous) << "amplitude " << amplitude;
        previous = e;
    }
}

// The contrast sensitivity filters at work: a 1-pixel black and white checkerboard is, seen from
// far enough, the grey of its mean light (sRGB 0.7354 is linear 0.5).
TEST(Metrics, FlipSeesAOnePixelCheckerboardAsGreyAt67PixelsPerDegreeButNotAt10) {
    Image board(48, 48, 3), grey(48, 48, 3, 0.7354f);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x)
            for (int c = 0; c < 3; ++c) board.at(x, y, c) = float((x + y) % 2);
    const double far = flip(grey, board, 67.0), near = flip(grey, board, 10.0);
    RecordProperty("flip_checkerboard_67ppd", std::to_string(far));
    RecordProperty("flip_checkerboard_10ppd", std::to_string(near));
    EXPECT_LT(far, 0.05);
    EXPECT_GT(near, 0.3);
}

// The chromatic path: two flat colours of the same luminance (so the same L*, and no edges or
// points) differ only in a* and b*.
TEST(Metrics, FlipScoresAColourShiftOfEqualLightnessAboveZero) {
    auto encode = [](double linear) {
        return float(linear <= 0.0031308 ? 12.92 * linear
                                         : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055);
    };
    // Linear grey 0.2 and a reddish colour of the same Y (Rec. 709 / sRGB weights).
    const double r = 0.4, b = 0.2, g = (0.2 - 0.2126729 * r - 0.0721750 * b) / 0.7151522;
    Image grey(32, 32, 3, encode(0.2)), shifted(32, 32, 3);
    for (std::size_t p = 0; p < shifted.pixels(); ++p) {
        shifted.data[p * 3 + 0] = encode(r);
        shifted.data[p * 3 + 1] = encode(g);
        shifted.data[p * 3 + 2] = encode(b);
    }
    // The premise: the encoded pair decodes to the same luminance.
    auto decode = [](float c) {
        return c <= 0.04045f ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    };
    const double yShifted = 0.2126729 * decode(shifted.data[0]) +
                            0.7151522 * decode(shifted.data[1]) +
                            0.0721750 * decode(shifted.data[2]);
    ASSERT_NEAR(yShifted, decode(grey.data[0]), 1e-5);
    const double e = flip(grey, shifted);
    RecordProperty("flip_equal_lightness_colour_shift", std::to_string(e));
    EXPECT_GT(e, 0.1);
}

TEST(Metrics, FlipStaysWithinZeroAndOne) {
    const Image scene = flipScene(40, 24);
    Image noise(40, 24, 3), black(40, 24, 3, 0.0f), white(40, 24, 3, 1.0f), green(40, 24, 3),
        blue(40, 24, 3);
    for (std::size_t i = 0; i < noise.data.size(); ++i) noise.data[i] = 0.5f + 0.5f * noiseAt(i);
    for (std::size_t p = 0; p < green.pixels(); ++p) {
        green.data[p * 3 + 1] = 1.0f;
        blue.data[p * 3 + 2] = 1.0f;
    }
    const std::pair<const Image*, const Image*> pairs[] = {
        {&black, &white}, {&white, &black}, {&green, &blue}, {&scene, &noise}, {&noise, &black}};
    for (auto [a, b] : pairs) {
        const Image map = flipMap(*a, *b);
        for (float v : map.data) {
            ASSERT_GE(v, 0.0f);
            ASSERT_LE(v, 1.0f);
        }
        EXPECT_GT(flip(*a, *b), 0.5);  // all of these are obviously different
    }
}

TEST(Metrics, FlipRejectsAViewerOutsideItsRange) {
    const Image a = flipScene(16, 16);
    EXPECT_THROW(flip(a, a, 0.5), std::invalid_argument);
    EXPECT_THROW(flip(a, a, std::nan("")), std::invalid_argument);
    EXPECT_THROW(flip(a, a, 2000.0), std::invalid_argument);
    EXPECT_THROW(flip(a, Image(16, 16, 1)), std::invalid_argument);
}

TEST(Metrics, BoxFilterAveragesEachBlockPerChannel) {
    Image a(4, 2, 2);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x) {
            a.at(x, y, 0) = float(x + 4 * y);  // blocks {0,1,4,5} and {2,3,6,7}
            a.at(x, y, 1) = 1.0f;
        }
    const Image b = boxFilter(a, 2);
    ASSERT_EQ(b.width, 2);
    ASSERT_EQ(b.height, 1);
    EXPECT_FLOAT_EQ(b.at(0, 0, 0), 2.5f);
    EXPECT_FLOAT_EQ(b.at(1, 0, 0), 4.5f);
    EXPECT_FLOAT_EQ(b.at(1, 0, 1), 1.0f);
    EXPECT_EQ(boxFilter(a, 1).data, a.data);
    EXPECT_THROW(boxFilter(a, 3), std::invalid_argument);
}

TEST(Metrics, BilinearResizeKeepsAConstantImage) {
    Image a(7, 5, 3, 0.3f);
    Image r = resizeBilinear(a, 16, 9);
    for (float v : r.data) EXPECT_NEAR(v, 0.3f, 1e-6f);
}

}  // namespace
}  // namespace bodhi::accuracy
