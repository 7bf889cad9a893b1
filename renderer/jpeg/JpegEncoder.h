#pragma once
// Baseline JPEG (4:2:0 or 4:4:4, Annex K tables scaled like libjpeg) in GL compute, so that only the
// compressed bytes leave the GPU. Reads an RGBA8 texture whose rows run top-down (the final
// stage); writes [byte count, 3 spare words, entropy-coded segment] into a ReadbackBuffer.
// Six passes: jpeg_dct.comp (colour, DCT, quantise; a workgroup per MCU), jpeg_huffman.comp
// (each block's code, an invocation per block), jpeg_stuff.comp (the bytes each block owns in
// its restart interval and how many need stuffing) and jpeg_pack.comp (each interval's codes
// joined and byte-stuffed: both an invocation per block), jpeg_scan.comp (prefix sum of interval
// sizes) and jpeg_gather.comp (intervals back to back into the host-visible buffer). The CPU
// then only wraps the segment in the header of codec/JpegStream.h and an EOI (finish()).
#include <cstdint>
#include <string>
#include <vector>

#include "codec/JpegStream.h"
#include "renderer/gl/Readback.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {

class JpegEncoder {
public:
    /// Compiles the six programs; throws gl::GlError (the caller falls back to the CPU).
    JpegEncoder();

    using Chroma = codec::jpeg::Chroma;

    /// MCUs per restart interval: every interval has gpu::kJpegRestartBlocks blocks.
    static constexpr int restartMcus(Chroma chroma) {
        return gpu::kJpegRestartBlocks / codec::jpeg::mcuBlocks(chroma);
    }

    /// Bytes the output buffer needs for a width x height image: the worst case of the entropy
    /// coder, so no image overflows it.
    static std::size_t outputBytes(int width, int height, Chroma chroma);
    /// Images larger than this (in output bytes) go to the CPU encoder instead: the worst-case
    /// buffers would cost more host memory than the frame is worth.
    static constexpr std::size_t kMaxOutputBytes = std::size_t(160) << 20;
    static bool fits(int width, int height, Chroma chroma) {
        return outputBytes(width, height, chroma) <= kMaxOutputBytes;
    }

    /// Queues the encode of `source` (RGBA8, top-down) at `quality` and `chroma` into `out` (at
    /// least outputBytes()). Nothing waits: read `out` after a fence behind this has signalled.
    void encode(const gl::Texture& source, int quality, Chroma chroma,
                const gl::ReadbackBuffer& out);

    /// Builds the JPEG file from a finished output buffer into `jpeg` (reusing its storage).
    /// False, with `error` set, if the buffer does not hold a plausible segment.
    static bool finish(const gl::ReadbackBuffer& out, int width, int height, int quality,
                       Chroma chroma, std::vector<std::uint8_t>& jpeg, std::string& error);

private:
    void resize(int width, int height, Chroma chroma);

    gl::Program mDct, mHuffman, mStuff, mPack, mScan, mGather;
    gl::Buffer mParams, mTables, mCoef{}, mCodes{}, mStuffCounts{}, mScratch{}, mSizes{};
    int mWidth = 0, mHeight = 0, mMcusX = 0, mMcusY = 0, mIntervals = 0, mQuality = -1;
    Chroma mChroma = Chroma::Sub420;
};

}  // namespace bodhi::render
