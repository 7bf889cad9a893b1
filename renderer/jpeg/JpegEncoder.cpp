#include "renderer/jpeg/JpegEncoder.h"

#include <array>
#include <cstring>

#include "codec/JpegStream.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {
namespace {

namespace jpeg = codec::jpeg;

using Chroma = codec::jpeg::Chroma;

int mcus(int pixels, Chroma chroma) {
    const int side = jpeg::mcuSide(chroma);
    return (pixels + side - 1) / side;
}

// Whole MCUs of both samplings in every interval.
static_assert(gpu::kJpegRestartBlocks % 6 == 0 && gpu::kJpegRestartBlocks % 3 == 0);
static_assert(gpu::kJpegBlockWords * 32 >= 11 + 11 + 63 * (16 + 10));

int intervalsFor(int mcuCount, Chroma chroma) {
    const int per = JpegEncoder::restartMcus(chroma);
    return (mcuCount + per - 1) / per;
}

// Scratch words one interval may need: its MCUs at their worst case and the RST marker.
constexpr int scratchWords(Chroma chroma) {
    return (JpegEncoder::restartMcus(chroma) * jpeg::maxMcuBytes(chroma) + 2 + 3) / 4;
}

// The block coder runs one invocation per block in a one-dimensional dispatch: an image that
// fits() has few enough blocks for GL's guaranteed 65535 groups along x (both samplings have
// the same blocks and scratch per interval).
static_assert(scratchWords(Chroma::Sub420) == scratchWords(Chroma::Full444));
static_assert(JpegEncoder::kMaxOutputBytes / (4 * scratchWords(Chroma::Sub420)) *
                      gpu::kJpegRestartBlocks / gpu::kJpegBlockGroup <
              65535);

std::vector<std::uint32_t> tableWords() {
    std::vector<std::uint32_t> w;
    for (const auto* spec :
         {&jpeg::dcLumaSpec(), &jpeg::acLumaSpec(), &jpeg::dcChromaSpec(), &jpeg::acChromaSpec()}) {
        const auto codes = jpeg::huffmanCodes(*spec);
        w.insert(w.end(), codes.begin(), codes.end());
    }
    // Where each natural-order coefficient goes in zig-zag order (jpeg_dct.comp writes them so).
    std::array<std::uint32_t, 64> zigzagOf{};
    for (std::uint32_t k = 0; k < 64; ++k) zigzagOf[jpeg::kZigZag[k]] = k;
    w.insert(w.end(), zigzagOf.begin(), zigzagOf.end());
    return w;
}

}  // namespace

JpegEncoder::JpegEncoder()
    : mDct(gl::Program::compute("jpeg_dct.comp")),
      mHuffman(gl::Program::compute("jpeg_huffman.comp")),
      mStuff(gl::Program::compute("jpeg_stuff.comp")),
      mPack(gl::Program::compute("jpeg_pack.comp")),
      mScan(gl::Program::compute("jpeg_scan.comp")),
      mGather(gl::Program::compute("jpeg_gather.comp")),
      mParams(gl::Buffer::create(sizeof(gpu::JpegParams))) {
    const auto words = tableWords();
    mTables = gl::Buffer::create(words.size() * 4, words.data(), 0);
}

std::size_t JpegEncoder::outputBytes(int width, int height, Chroma chroma) {
    const std::size_t intervals =
        static_cast<std::size_t>(intervalsFor(mcus(width, chroma) * mcus(height, chroma), chroma));
    return (gpu::kJpegOutHeaderWords + intervals * std::size_t(scratchWords(chroma))) * 4;
}

void JpegEncoder::resize(int width, int height, Chroma chroma) {
    if (width == mWidth && height == mHeight && chroma == mChroma) return;
    mWidth = width;
    mHeight = height;
    mChroma = chroma;
    mMcusX = mcus(width, chroma);
    mMcusY = mcus(height, chroma);
    const std::size_t mcuCount = std::size_t(mMcusX) * mMcusY;
    mIntervals = intervalsFor(static_cast<int>(mcuCount), chroma);
    // Grown, never shrunk: sessions that alternate sizes or chroma sampling reuse them.
    const auto atLeast = [](gl::Buffer& b, std::size_t bytes) {
        if (b.size() < bytes) b = gl::Buffer::create(bytes, nullptr, 0);
    };
    atLeast(mCoef, mcuCount * jpeg::mcuBlocks(chroma) * 64 * 4);
    atLeast(mCodes, mcuCount * jpeg::mcuBlocks(chroma) * (gpu::kJpegBlockWords + 1) * 4);
    atLeast(mStuffCounts, mcuCount * jpeg::mcuBlocks(chroma) * 4);
    atLeast(mScratch, std::size_t(mIntervals) * scratchWords(chroma) * 4);
    atLeast(mSizes, (gpu::kJpegSizesHeaderWords + std::size_t(mIntervals)) * 4);
    mQuality = -1;
}

void JpegEncoder::encode(const gl::Texture& source, int quality, Chroma chroma,
                         const gl::ReadbackBuffer& out) {
    const int w = source.width(), h = source.height();
    if (out.size() < outputBytes(w, h, chroma)) throw gl::GlError("JPEG output buffer too small");
    const bool resized = w != mWidth || h != mHeight || chroma != mChroma;
    resize(w, h, chroma);
    if (resized || quality != mQuality) {
        gpu::JpegParams p{};
        p.size = {w, h, mMcusX, mMcusY};
        p.coding = {restartMcus(chroma), mIntervals, scratchWords(chroma), mMcusX * mMcusY};
        p.chroma = {chroma == Chroma::Full444 ? 1 : 0, 0, 0, 0};
        const auto lq = jpeg::lumaQuant(quality), cq = jpeg::chromaQuant(quality);
        for (int i = 0; i < 128; ++i)
            p.quant[i / 4][i % 4] = 1.0f / float(i < 64 ? lq[i] : cq[i - 64]);
        mParams.upload(&p, sizeof p);
        mQuality = quality;
    }
    gl::bindUniformBlock(gpu::kUboJpeg, mParams);
    gl::bindStorage(gpu::kSsboJpegCoef, mCoef);
    gl::bindStorage(gpu::kSsboJpegTables, mTables);
    gl::bindStorage(gpu::kSsboJpegScratch, mScratch);
    gl::bindStorage(gpu::kSsboJpegSizes, mSizes);
    gl::bindStorage(gpu::kSsboJpegCodes, mCodes);
    gl::bindStorage(gpu::kSsboJpegStuff, mStuffCounts);
    gl::bindStorage(gpu::kSsboJpegOut, out);
    gl::bindTexture(gpu::kTexInput, source);
    // One workgroup per 16x16 pixels: one 4:2:0 MCU or 2x2 of 4:4:4's.
    gl::dispatch(mDct, (w + 15) / 16, (h + 15) / 16);
    // The block coder, the stuffing count and the packer: an invocation per block each.
    const int blockGroups =
        (mMcusX * mMcusY * jpeg::mcuBlocks(chroma) + gpu::kJpegBlockGroup - 1) /
        gpu::kJpegBlockGroup;
    gl::dispatch(mHuffman, blockGroups);
    gl::dispatch(mStuff, blockGroups);
    gl::dispatch(mPack, blockGroups);
    gl::dispatch(mScan, 1);
    gl::dispatchIndirect(mGather, mSizes, 4);  // words 1..3 of the sizes buffer
    // The CPU reads the mapped buffer once the frame's fence signals.
    gl::barrierForMappedReads();
}

bool JpegEncoder::finish(const gl::ReadbackBuffer& out, int width, int height, int quality,
                         Chroma chroma, std::vector<std::uint8_t>& jpeg, std::string& error) {
    std::uint32_t total = 0;
    std::memcpy(&total, out.data(), 4);
    const std::size_t dataOffset = std::size_t(gpu::kJpegOutHeaderWords) * 4;
    if (total == 0 || total > out.size() - dataOffset) {
        error = "GPU JPEG encoder produced " + std::to_string(total) + " bytes";
        return false;
    }
    jpeg::writeHeader(jpeg, width, height, quality, restartMcus(chroma), chroma);
    const std::size_t head = jpeg.size();
    jpeg.resize(head + total + 2);
    std::memcpy(jpeg.data() + head, out.data() + dataOffset, total);
    jpeg[head + total] = 0xFF;
    jpeg[head + total + 1] = 0xD9;  // EOI
    return true;
}

}  // namespace bodhi::render
