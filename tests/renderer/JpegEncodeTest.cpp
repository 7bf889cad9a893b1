// The GL compute JPEG encoder (renderer/jpeg/) on the machine's EGL device (llvmpipe in CI):
// every stream must decode through TurboJPEG with no warning, be structurally what the header
// says (restart markers in sequence, stuffing), and come within a stated margin of TurboJPEG's
// own PSNR at the same quality. Then the renderer's asynchronous path: submit/poll, the final
// stage as GPU JPEG bytes, and stage readbacks through the frame ring.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

#include "codec/ImageCodec.h"
#include "codec/JpegStream.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/Gl.h"
#include "renderer/gpu/Shared.h"
#include "renderer/jpeg/JpegEncoder.h"
#include "tests/JpegFacts.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;
using codec::jpeg::Chroma;

namespace {

// The GPU encoder's float DCT is at least as precise as TurboJPEG's fast integer DCT; colour
// rounding differs. Its PSNR may fall at most this far below TurboJPEG's at the same quality.
constexpr double kPsnrMarginDb = 0.5;

struct Image {
    int w = 0, h = 0;
    std::vector<std::uint8_t> rgba;
};

// Render-like: smooth colour gradients with sharp edges in brightness (a 7x5 checker), so 4:2:0
// costs little and the PSNR measures the transform and the entropy coder.
Image gradientWithDetail(int w, int h) {
    Image im{w, h, std::vector<std::uint8_t>(std::size_t(w) * h * 4)};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = &im.rgba[(std::size_t(y) * w + x) * 4];
            const float k = ((x / 7) + (y / 5)) % 2 == 0 ? 1.0f : 0.7f;
            p[0] = static_cast<std::uint8_t>(k * float(x * 255 / std::max(1, w - 1)));
            p[1] = static_cast<std::uint8_t>(k * float(y * 255 / std::max(1, h - 1)));
            p[2] = static_cast<std::uint8_t>(k * 160.0f);
            p[3] = 255;
        }
    return im;
}

Image flat(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    Image im{w, h, std::vector<std::uint8_t>(std::size_t(w) * h * 4)};
    for (std::size_t i = 0; i < im.rgba.size(); i += 4) {
        im.rgba[i] = r;
        im.rgba[i + 1] = g;
        im.rgba[i + 2] = b;
        im.rgba[i + 3] = 255;
    }
    return im;
}

Image noise(int w, int h, std::uint32_t seed) {
    Image im{w, h, std::vector<std::uint8_t>(std::size_t(w) * h * 4)};
    std::mt19937 rng(seed);
    for (std::size_t i = 0; i < im.rgba.size(); ++i) im.rgba[i] = static_cast<std::uint8_t>(rng());
    for (std::size_t i = 3; i < im.rgba.size(); i += 4) im.rgba[i] = 255;
    return im;
}

double psnr(const Image& a, const std::vector<std::uint8_t>& b) {
    double se = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = double(a.rgba[i]) - double(b[i]);
        se += d * d;
        ++n;
    }
    const double mse = se / double(n);
    return mse <= 1e-12 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

class GpuJpeg : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        sContext = new gl::EglContext(-1, false);
        sEncoder = new render::JpegEncoder();
    }
    static void TearDownTestSuite() {
        delete sEncoder;
        delete sContext;
        sEncoder = nullptr;
        sContext = nullptr;
    }

    static std::vector<std::uint8_t> encode(const Image& im, int quality,
                                            Chroma chroma = Chroma::Sub420) {
        auto tex = gl::Texture::create2D(GL_RGBA8, im.w, im.h);
        glTextureSubImage2D(tex.get(), 0, 0, 0, im.w, im.h, GL_RGBA, GL_UNSIGNED_BYTE,
                            im.rgba.data());
        auto out =
            gl::ReadbackBuffer::create(render::JpegEncoder::outputBytes(im.w, im.h, chroma));
        sEncoder->encode(tex, quality, chroma, out);
        auto fence = gl::Fence::insert();
        EXPECT_TRUE(fence.wait(60'000'000'000ull));
        std::vector<std::uint8_t> jpeg;
        std::string error;
        EXPECT_TRUE(render::JpegEncoder::finish(out, im.w, im.h, quality, chroma, jpeg, error))
            << error;
        return jpeg;
    }

    /// Decodes strictly (a warning fails) and compares with the source and with TurboJPEG.
    static void expectAsGoodAsTurboJpeg(const Image& im, int quality, double minPsnr,
                                        Chroma chroma = Chroma::Sub420) {
        const auto gpu = encode(im, quality, chroma);
        codec::DecodedImage d;
        ASSERT_NO_THROW(d = codec::decodeJpeg(gpu)) << im.w << "x" << im.h << " q" << quality;
        ASSERT_EQ(d.width, im.w);
        ASSERT_EQ(d.height, im.h);
        const auto cpu = codec::encodeJpeg(im.rgba, im.w, im.h, quality, chroma);
        const double gpuPsnr = psnr(im, d.rgba8);
        const double cpuPsnr = psnr(im, codec::decodeJpeg(cpu).rgba8);
        EXPECT_GE(gpuPsnr, cpuPsnr - kPsnrMarginDb)
            << im.w << "x" << im.h << " q" << quality << ": GPU " << gpu.size() << " B, CPU "
            << cpu.size() << " B";
        EXPECT_GE(gpuPsnr, minPsnr) << im.w << "x" << im.h << " q" << quality;
        // Restart markers and interval padding cost a few percent (most on tiny images).
        EXPECT_LE(double(gpu.size()), 1.12 * double(cpu.size()) + 64.0);
        std::printf("%dx%d q%d %s: GPU %.2f dB %zu B, TurboJPEG %.2f dB %zu B\n", im.w, im.h,
                    quality, chroma == Chroma::Full444 ? "4:4:4" : "4:2:0", gpuPsnr, gpu.size(),
                    cpuPsnr, cpu.size());
    }

    static gl::EglContext* sContext;
    static render::JpegEncoder* sEncoder;
};

gl::EglContext* GpuJpeg::sContext = nullptr;
render::JpegEncoder* GpuJpeg::sEncoder = nullptr;

}  // namespace

TEST(JpegStream, HuffmanTablesAreCompletePrefixCodes) {
    for (const auto* spec : {&codec::jpeg::dcLumaSpec(), &codec::jpeg::dcChromaSpec(),
                             &codec::jpeg::acLumaSpec(), &codec::jpeg::acChromaSpec()}) {
        std::size_t n = 0;
        double kraft = 0;
        for (int l = 0; l < 16; ++l) {
            n += spec->counts[l];
            kraft += spec->counts[l] * std::ldexp(1.0, -(l + 1));
        }
        EXPECT_EQ(n, spec->symbols.size());
        EXPECT_LT(kraft, 1.0);  // JPEG reserves the all-ones code
        const auto codes = codec::jpeg::huffmanCodes(*spec);
        for (auto sym : spec->symbols) EXPECT_NE(codes[sym] >> 16, 0u);
    }
}

TEST(JpegStream, QualityScalesTheAnnexKTablesLikeLibjpeg) {
    EXPECT_EQ(codec::jpeg::lumaQuant(50)[0], 16);  // q50 is Annex K itself
    EXPECT_EQ(codec::jpeg::chromaQuant(50)[63], 99);
    EXPECT_EQ(codec::jpeg::lumaQuant(100)[0], 1);
    EXPECT_EQ(codec::jpeg::lumaQuant(1)[0], 255);  // baseline caps at 8 bits
    EXPECT_EQ(codec::jpeg::lumaQuant(85)[0], 5);   // (16 * 30 + 50) / 100
}

TEST_F(GpuJpeg, OddSizesDecodeAsWellAsTurboJpeg) {
    for (auto [w, h] : {std::pair{33, 17}, std::pair{16, 16}, std::pair{1000, 563}})
        expectAsGoodAsTurboJpeg(gradientWithDetail(w, h), 85, 29.0);
}

TEST_F(GpuJpeg, QualityOneAndHundredDecode) {
    expectAsGoodAsTurboJpeg(gradientWithDetail(71, 45), 1, 17.0);
    expectAsGoodAsTurboJpeg(gradientWithDetail(71, 45), 100, 34.0);
}

TEST_F(GpuJpeg, NoiseAtQualityHundredFitsTheBufferAndDecodes) {
    // Incompressible input at the finest tables: the entropy coder's worst realistic case (the
    // PSNR is low for both encoders: 4:2:0 drops most of the noise's chroma).
    expectAsGoodAsTurboJpeg(noise(97, 61, 7), 100, 12.0);
    expectAsGoodAsTurboJpeg(noise(64, 48, 9), 30, 10.5);
}

TEST_F(GpuJpeg, FlatImageDecodesToItsColour) {
    const Image im = flat(40, 24, 200, 30, 90);
    const auto d = codec::decodeJpeg(encode(im, 85));
    int worst = 0;
    for (std::size_t i = 0; i < d.rgba8.size(); ++i)
        if (i % 4 != 3) worst = std::max(worst, std::abs(int(d.rgba8[i]) - int(im.rgba[i])));
    EXPECT_LE(worst, 3);
}

TEST_F(GpuJpeg, StreamHasRestartMarkersInSequenceAndStuffedBytes) {
    const Image im = noise(100, 50, 3);  // 7 x 4 MCUs: 7 intervals of 4 MCUs (24 blocks)
    const auto jpeg = encode(im, 90);
    ASSERT_GE(jpeg.size(), 4u);
    EXPECT_EQ(jpeg[0], 0xFF);
    EXPECT_EQ(jpeg[1], 0xD8);
    EXPECT_EQ(jpeg[jpeg.size() - 2], 0xFF);
    EXPECT_EQ(jpeg[jpeg.size() - 1], 0xD9);
    const auto head = codec::jpeg::header(im.w, im.h, 90, render::JpegEncoder::restartMcus(Chroma::Sub420));
    ASSERT_TRUE(std::equal(head.begin(), head.end(), jpeg.begin()));
    // In the entropy segment every 0xFF is stuffed (0x00) or a restart marker, in order.
    int next = 0, markers = 0;
    for (std::size_t i = head.size(); i + 2 < jpeg.size(); ++i) {
        if (jpeg[i] != 0xFF) continue;
        const std::uint8_t m = jpeg[++i];
        if (m == 0x00) continue;
        ASSERT_EQ(m, 0xD0 + next) << "at byte " << i;
        next = (next + 1) % 8;
        ++markers;
    }
    const int mcus = ((im.w + 15) / 16) * ((im.h + 15) / 16);
    const int per = render::JpegEncoder::restartMcus(Chroma::Sub420);
    EXPECT_EQ(per, 4);
    const int intervals = (mcus + per - 1) / per;
    EXPECT_EQ(markers, intervals - 1);
}

// 4:4:4: 8x8 MCUs of three blocks, two by two in each 16x16 workgroup, so sizes that are not a
// multiple of 16 leave a workgroup's right or bottom MCUs outside the image.
TEST_F(GpuJpeg, FullChromaDecodesAsWellAsTurboJpeg) {
    for (auto [w, h] : {std::pair{33, 17}, std::pair{8, 8}, std::pair{24, 40}, std::pair{1000, 563}})
        expectAsGoodAsTurboJpeg(gradientWithDetail(w, h), 85, 29.0, Chroma::Full444);
    expectAsGoodAsTurboJpeg(noise(97, 61, 7), 100, 20.0, Chroma::Full444);
    expectAsGoodAsTurboJpeg(gradientWithDetail(71, 45), 1, 17.0, Chroma::Full444);
}

// Columns alternating red and blue, one pixel each: 4:2:0 averages them to purple, 4:4:4 keeps
// them. Both encoders say which they wrote in the frame header (SOF0's luma sampling factors).
TEST_F(GpuJpeg, FullChromaKeepsTheColourDetailSubsamplingAverages) {
    Image im = flat(64, 32, 0, 0, 0);
    for (int y = 0; y < im.h; ++y)
        for (int x = 0; x < im.w; ++x) {
            std::uint8_t* p = &im.rgba[(std::size_t(y) * im.w + x) * 4];
            p[0] = x % 2 == 0 ? 220 : 20;
            p[1] = 40;
            p[2] = x % 2 == 0 ? 20 : 220;
        }
    for (bool gpuEncoder : {true, false}) {
        auto encodeWith = [&](Chroma c) {
            return gpuEncoder ? encode(im, 90, c) : codec::encodeJpeg(im.rgba, im.w, im.h, 90, c);
        };
        const auto sub = encodeWith(Chroma::Sub420), full = encodeWith(Chroma::Full444);
        EXPECT_EQ(test::jpegFacts(sub).lumaSampling, 0x22);
        EXPECT_EQ(test::jpegFacts(full).lumaSampling, 0x11);
        const double subPsnr = psnr(im, codec::decodeJpeg(sub).rgba8);
        const double fullPsnr = psnr(im, codec::decodeJpeg(full).rgba8);
        EXPECT_LT(subPsnr, 20.0) << (gpuEncoder ? "GPU" : "TurboJPEG");
        EXPECT_GT(fullPsnr, subPsnr + 10.0) << (gpuEncoder ? "GPU" : "TurboJPEG");
    }
}

TEST_F(GpuJpeg, FullChromaRestartIntervalsCountEightByEightMcus) {
    const Image im = noise(100, 50, 5);  // 13 x 7 MCUs of 8x8: 12 intervals of 8 (24 blocks)
    const auto jpeg = encode(im, 90, Chroma::Full444);
    const auto head = codec::jpeg::header(im.w, im.h, 90, render::JpegEncoder::restartMcus(Chroma::Full444),
                                         Chroma::Full444);
    ASSERT_GT(jpeg.size(), head.size());
    ASSERT_TRUE(std::equal(head.begin(), head.end(), jpeg.begin()));
    int markers = 0;
    for (std::size_t i = head.size(); i + 2 < jpeg.size(); ++i)
        if (jpeg[i] == 0xFF && jpeg[i + 1] != 0x00) ++markers, ++i;
    const int per = render::JpegEncoder::restartMcus(Chroma::Full444);
    EXPECT_EQ(per, 8);
    const int intervals = (13 * 7 + per - 1) / per;
    EXPECT_EQ(markers, intervals - 1);
    EXPECT_NO_THROW(codec::decodeJpeg(jpeg));
}

TEST(AsyncRenderer, FramesInFlightCompleteInOrderWithGpuJpegAndStages) {
    const auto dir = test::tempDir("async");
    auto r = test::makeRenderer(
        dir, {test::quad(1, 0.0f, {-2, -2}, {2, 2}), test::uvSphere({0, 0.5f, 0}, 0.5f, 24, 12)});
    ASSERT_TRUE(r.info().gpuJpeg) << r.info().gpuJpegNote;
    core::FrameDesc d = test::cameraDesc({2, 1.5f, 2}, {0, 0.4f, 0}, 72, 40);
    d.format = core::ImageFormat::Jpeg;
    d.stages = {core::Stage::Normals, core::Stage::Final};
    const core::FrameImage cpu = r.render(d);  // GPU JPEG off: RGBA8 of every stage
    ASSERT_TRUE(cpu.ok()) << cpu.error;
    ASSERT_TRUE(r.setGpuJpeg(true));

    std::vector<std::uint64_t> order;
    std::vector<core::FrameImage> got;
    for (int i = 0; i < 5; ++i)
        r.submit(d, [&](core::FrameImage f) {
            order.push_back(f.frameId);
            got.push_back(std::move(f));
        });
    EXPECT_LE(r.framesInFlight(), r.maxFramesInFlight());
    while (r.framesInFlight() > 0) r.poll(1000.0);
    ASSERT_EQ(got.size(), 5u);
    EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
    for (const auto& f : got) {
        ASSERT_TRUE(f.ok()) << f.error;
        const auto& fin = test::stageOf(f, core::Stage::Final);
        EXPECT_TRUE(fin.rgba8.empty());  // only the JPEG bytes came back
        const auto dec = codec::decodeJpeg(fin.jpeg);
        Image src{cpu.stages[1].width, cpu.stages[1].height,
                  test::stageOf(cpu, core::Stage::Final).rgba8};
        EXPECT_GE(psnr(src, dec.rgba8), 30.0);
        EXPECT_EQ(test::stageOf(f, core::Stage::Normals).rgba8,
                  test::stageOf(cpu, core::Stage::Normals).rgba8);
        bool timed = false;
        for (const auto& p : f.passes) timed = timed || p.name == "jpeg";
        EXPECT_TRUE(timed);
    }
    // A PNG frame is not the GPU encoder's: its final stage comes back as pixels.
    d.format = core::ImageFormat::Png;
    const auto png = r.render(d);
    EXPECT_EQ(test::stageOf(png, core::Stage::Final).rgba8,
              test::stageOf(cpu, core::Stage::Final).rgba8);
}

TEST(AsyncRenderer, WithoutTheGpuEncoderJpegFramesComeBackAsPixels) {
    const auto dir = test::tempDir("nogpujpeg");
    render::RendererOptions o;
    o.scenePath = test::writeScene(dir, "scene", {test::quad(1, 0.0f, {-2, -2}, {2, 2})});
    o.assetDir = dir.string();
    o.log = false;
    o.gpuJpeg = false;  // as when its shaders do not build on a driver
    render::Renderer r(o);
    EXPECT_FALSE(r.info().gpuJpeg);
    EXPECT_FALSE(r.info().gpuJpegNote.empty());
    EXPECT_FALSE(r.setGpuJpeg(true));
    core::FrameDesc d = test::cameraDesc({2, 1.5f, 2}, {0, 0, 0}, 40, 24);
    d.format = core::ImageFormat::Jpeg;
    d.stages = {core::Stage::Final};
    const auto f = r.render(d);
    ASSERT_TRUE(f.ok()) << f.error;
    EXPECT_TRUE(f.stages[0].jpeg.empty());
    EXPECT_EQ(f.stages[0].rgba8.size(), std::size_t(40) * 24 * 4);
}

// setLendPixels: the stages read back come as the renderer's own memory instead of a copy; the
// renderer must not write into it while a FrameImage holds it, must copy again past its limit,
// and must take it back when the last holder (on any thread) lets go.
TEST(AsyncRenderer, LentPixelsMatchCopiedOnesAndAreNotReusedWhileHeld) {
    const auto dir = test::tempDir("lend");
    auto r = test::makeRenderer(
        dir, {test::quad(1, 0.0f, {-2, -2}, {2, 2}), test::uvSphere({0, 0.5f, 0}, 0.5f, 24, 12)});
    core::FrameDesc d = test::cameraDesc({2, 1.5f, 2}, {0, 0.4f, 0}, 48, 32);
    d.format = core::ImageFormat::Png;  // the final stage is read back too
    d.stages = {core::Stage::Normals, core::Stage::Final};
    core::FrameDesc other = test::cameraDesc({-2, 1.0f, 1.5f}, {0, 0.4f, 0}, 48, 32);
    other.format = d.format;
    other.stages = d.stages;
    const core::FrameImage copied = r.render(d);
    const core::FrameImage copiedOther = r.render(other);
    ASSERT_TRUE(copied.ok() && copiedOther.ok());
    auto bytes = [](const core::StageImage& s) {
        auto p = s.pixels();
        return std::vector<std::uint8_t>(p.begin(), p.end());
    };
    ASSERT_NE(bytes(copied.stages[1]), bytes(copiedOther.stages[1]));
    EXPECT_EQ(r.framesLent(), 0u);

    ASSERT_TRUE(r.setLendPixels(true));
    const core::FrameImage held = r.render(d);
    ASSERT_TRUE(held.ok()) << held.error;
    for (std::size_t i = 0; i < held.stages.size(); ++i) {
        EXPECT_TRUE(held.stages[i].rgba8.empty());
        ASSERT_TRUE(held.stages[i].lentRgba8);
        EXPECT_EQ(bytes(held.stages[i]), bytes(copied.stages[i]));
    }
    EXPECT_EQ(r.framesLent(), 1u);

    // More frames than the limit, all held, through the asynchronous path: the first one's
    // memory keeps its pixels, no more than kMaxLentFrames are lent, the rest are copies.
    std::vector<core::FrameImage> more;
    for (std::size_t i = 0; i < render::kMaxLentFrames + 2 * render::kFramesInFlight; ++i)
        r.submit(other, [&](core::FrameImage f) { more.push_back(std::move(f)); });
    while (r.framesInFlight() > 0) r.poll(1000.0);
    ASSERT_EQ(more.size(), render::kMaxLentFrames + 2 * render::kFramesInFlight);
    EXPECT_EQ(r.framesLent(), render::kMaxLentFrames);
    std::size_t copies = 0;
    for (const auto& f : more) {
        ASSERT_TRUE(f.ok()) << f.error;
        copies += !f.stages[1].rgba8.empty();
        for (std::size_t i = 0; i < f.stages.size(); ++i)
            EXPECT_EQ(bytes(f.stages[i]), bytes(copiedOther.stages[i]));
    }
    EXPECT_EQ(copies, more.size() - (render::kMaxLentFrames - 1));
    for (std::size_t i = 0; i < held.stages.size(); ++i)
        EXPECT_EQ(bytes(held.stages[i]), bytes(copied.stages[i])) << "overwritten while held";

    // Let go of them on another thread, as an encode thread does: all taken back.
    std::thread([frames = std::move(more)]() mutable { frames.clear(); }).join();
    EXPECT_EQ(r.framesLent(), 1u);
    const core::FrameImage again = r.render(other);
    ASSERT_TRUE(again.stages[1].lentRgba8);
    EXPECT_EQ(bytes(again.stages[1]), bytes(copiedOther.stages[1]));
    for (std::size_t i = 0; i < held.stages.size(); ++i)
        EXPECT_EQ(bytes(held.stages[i]), bytes(copied.stages[i]));
}
