// Metrics against known answers and against scikit-image (tools/accuracy_expected.py).
#include <gtest/gtest.h>

#include <cmath>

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

TEST(Metrics, BilinearResizeKeepsAConstantImage) {
    Image a(7, 5, 3, 0.3f);
    Image r = resizeBilinear(a, 16, 9);
    for (float v : r.data) EXPECT_NEAR(v, 0.3f, 1e-6f);
}

}  // namespace
}  // namespace bodhi::accuracy
