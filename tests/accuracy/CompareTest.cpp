// `bodhi compare` (accuracy::runCompare) and the display images it reads.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "accuracy/Commands.h"
#include "accuracy/ImageFiles.h"
#include "codec/ImageCodec.h"

namespace bodhi::accuracy {
namespace {

// A 48x32 RGBA8 gradient with a bright square, and a copy with every pixel's red raised.
std::vector<std::uint8_t> pattern(int w, int h, int redShift) {
    std::vector<std::uint8_t> px(std::size_t(w) * h * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = &px[(std::size_t(y) * w + x) * 4];
            bool square = x > 10 && x < 20 && y > 8 && y < 18;
            p[0] = std::uint8_t(std::min(255, x * 5 + redShift));
            p[1] = std::uint8_t(square ? 240 : y * 7);
            p[2] = 90;
            p[3] = 255;
        }
    return px;
}

std::string tempPath(const std::string& name) {
    return (std::filesystem::temp_directory_path() / ("bodhi-compare-" + name)).string();
}

std::string writePngFile(const std::string& name, int w, int h, int redShift) {
    const std::string path = tempPath(name);
    codec::writeFile(path, codec::encodePng(pattern(w, h, redShift), w, h));
    return path;
}

CompareRun pairOf(const std::string& truth, const std::string& test, bool json) {
    CompareRun run;
    run.truth = truth;
    run.test = test;
    run.json = json;
    return run;
}

nlohmann::json compareJson(const CompareRun& run, int& rc) {
    testing::internal::CaptureStdout();
    rc = runCompare(run);
    const std::string out = testing::internal::GetCapturedStdout();
    return out.empty() ? nlohmann::json() : nlohmann::json::parse(out);
}

TEST(Compare, ReadsPngAndJpegByTheirBytesNotTheirNames) {
    // A PNG named .jpg reads as the PNG it is, exactly.
    const std::string png = writePngFile("png-named.jpg", 48, 32, 0);
    const Image a = readDisplayImage(png);
    ASSERT_EQ(a.width, 48);
    ASSERT_EQ(a.height, 32);
    EXPECT_FLOAT_EQ(a.at(15, 12, 1), 240.0f / 255.0f);
    // A JPEG reads within its compression error.
    const std::string jpg = tempPath("jpeg-named.png");
    codec::writeFile(jpg, codec::encodeJpeg(pattern(48, 32, 0), 48, 32, 95));
    const Image b = readDisplayImage(jpg);
    ASSERT_EQ(b.width, 48);
    EXPECT_NEAR(b.at(15, 12, 1), a.at(15, 12, 1), 0.05);
}

TEST(Compare, RefusesAFileThatIsNeitherNamingIt) {
    const std::string path = tempPath("not-an-image.png");
    codec::writeFile(path, std::vector<std::uint8_t>{'h', 'e', 'l', 'l', 'o', '\n', 0, 1, 2});
    try {
        readDisplayImage(path);
        FAIL() << "should throw";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    CompareRun run = pairOf(path, path, false);
    EXPECT_EQ(runCompare(run), 1);
}

TEST(Compare, AnImageAgainstItselfScoresPerfectly) {
    const std::string a = writePngFile("same.png", 48, 32, 0);
    CompareRun run = pairOf(a, a, true);
    int rc = -1;
    const nlohmann::json j = compareJson(run, rc);
    EXPECT_EQ(rc, 0);
    EXPECT_TRUE(j.at("psnr").is_null()) << "identical images: PSNR is infinite, written as null";
    EXPECT_EQ(j.at("ssim").get<double>(), 1.0);
    EXPECT_EQ(j.at("flip").get<double>(), 0.0);
    EXPECT_EQ(j.at("width").get<int>(), 48);
}

TEST(Compare, ScoresADifferentImageAsTheMetricsDoAndWritesItsFlipMap) {
    const std::string a = writePngFile("truth.png", 48, 32, 0);
    const std::string b = writePngFile("shifted.png", 48, 32, 40);
    CompareRun run = pairOf(a, b, true);
    run.flipMap = tempPath("flip-map.png");
    std::filesystem::remove(run.flipMap);
    int rc = -1;
    const nlohmann::json j = compareJson(run, rc);
    ASSERT_EQ(rc, 0);
    const Image ta = readDisplayImage(a), tb = readDisplayImage(b);
    EXPECT_DOUBLE_EQ(j.at("psnr").get<double>(), psnr(ta, tb));
    EXPECT_DOUBLE_EQ(j.at("ssim").get<double>(), ssim(ta, tb));
    EXPECT_NEAR(j.at("flip").get<double>(), flip(ta, tb), 1e-6);
    EXPECT_GT(j.at("flip").get<double>(), 0.0);
    const Image map = readDisplayImage(run.flipMap);
    EXPECT_EQ(map.width, 48);
    EXPECT_EQ(map.height, 32);
}

TEST(Compare, ScoresTheTestImageAsItDecodesAfterJpegWhenAsked) {
    const std::string a = writePngFile("jpeg-truth.png", 48, 32, 0);
    CompareRun run = pairOf(a, a, true);
    run.jpegQuality = 50;
    int rc = -1;
    const nlohmann::json j = compareJson(run, rc);
    ASSERT_EQ(rc, 0);
    // The same file against itself, but through JPEG 50: the codec's own loss, exactly.
    const std::vector<std::uint8_t> rgba = pattern(48, 32, 0);
    const codec::DecodedImage d = codec::decodeJpeg(codec::encodeJpeg(rgba, 48, 32, 50));
    const Image jpeg = rgb8ToImage(d.rgba8, d.width, d.height);
    EXPECT_DOUBLE_EQ(j.at("ssim").get<double>(), ssim(readDisplayImage(a), jpeg));
    EXPECT_LT(j.at("ssim").get<double>(), 1.0);
    EXPECT_EQ(j.at("jpeg_quality").get<int>(), 50);
}

TEST(Compare, RefusesImagesOfDifferentSizes) {
    const CompareRun run =
        pairOf(writePngFile("big.png", 48, 32, 0), writePngFile("small.png", 32, 32, 0), false);
    EXPECT_EQ(runCompare(run), 1);
}

}  // namespace
}  // namespace bodhi::accuracy
