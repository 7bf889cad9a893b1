#include "codec/ImageCodec.h"

#include <turbojpeg.h>

#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace bodhi::codec {
namespace {

struct TjDeleter {
    void operator()(void* h) const { tjDestroy(h); }
};
using TjHandle = std::unique_ptr<void, TjDeleter>;

void* threadCompressor() {
    thread_local TjHandle handle(tjInitCompress());
    if (!handle) throw CodecError("tjInitCompress failed");
    return handle.get();
}

void checkSize(std::size_t have, int width, int height, int channels) {
    if (width <= 0 || height <= 0 ||
        have != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * channels)
        throw CodecError("image buffer does not match " + std::to_string(width) + "x" +
                         std::to_string(height));
}

// OpenEXR reads and writes through these streams so EXR never touches the file system.
class MemOStream : public Imf::OStream {
public:
    MemOStream() : Imf::OStream("memory") {}
    void write(const char c[], int n) override {
        if (mPos + n > mData.size()) mData.resize(mPos + n);
        std::memcpy(mData.data() + mPos, c, n);
        mPos += n;
    }
    uint64_t tellp() override { return mPos; }
    void seekp(uint64_t pos) override { mPos = pos; }
    std::vector<std::uint8_t> mData;
    std::size_t mPos = 0;
};

class MemIStream : public Imf::IStream {
public:
    explicit MemIStream(std::span<const std::uint8_t> d) : Imf::IStream("memory"), mData(d) {}
    bool read(char c[], int n) override {
        if (n < 0 || mPos + n > mData.size()) throw CodecError("EXR data truncated");
        std::memcpy(c, mData.data() + mPos, n);
        mPos += n;
        return mPos < mData.size();
    }
    uint64_t tellg() override { return mPos; }
    void seekg(uint64_t pos) override { mPos = pos; }
    void clear() override {}

private:
    std::span<const std::uint8_t> mData;
    std::size_t mPos = 0;
};

}  // namespace

std::span<const std::uint8_t> encodeJpegView(std::span<const std::uint8_t> rgba, int width,
                                             int height, int quality, jpeg::Chroma chroma) {
    checkSize(rgba.size(), width, height, 4);
    const int samp = chroma == jpeg::Chroma::Full444 ? TJSAMP_444 : TJSAMP_420;
    // TurboJPEG's own worst-case bound, so it never reallocates (TJFLAG_NOREALLOC). The bound
    // is far above what a frame needs (4096x4096 at 4:4:4: 100 MB for a few MB of JPEG), so the
    // buffer is left uninitialised: pages the encoder never writes are never made resident, and
    // an encode thread that once served a large frame keeps its address space, not its memory.
    struct Buffer {
        std::unique_ptr<unsigned char[]> data;
        unsigned long size = 0;
    };
    thread_local Buffer buffer;
    const unsigned long bound = tjBufSize(width, height, samp);
    if (bound == static_cast<unsigned long>(-1)) throw CodecError("JPEG size out of range");
    if (buffer.size < bound) {
        buffer.data.reset();
        buffer.data = std::make_unique_for_overwrite<unsigned char[]>(bound);
        buffer.size = bound;
    }
    unsigned char* out = buffer.data.get();
    unsigned long size = bound;
    const int q = std::clamp(quality, 1, 100);
    if (tjCompress2(threadCompressor(), rgba.data(), width, 0, height, TJPF_RGBA, &out, &size,
                    samp, q, TJFLAG_FASTDCT | TJFLAG_NOREALLOC) != 0)
        throw CodecError("JPEG encode failed: " + std::string(tjGetErrorStr2(threadCompressor())));
    return {buffer.data.get(), size};
}

std::vector<std::uint8_t> encodeJpeg(std::span<const std::uint8_t> rgba, int width, int height,
                                     int quality, jpeg::Chroma chroma) {
    const auto view = encodeJpegView(rgba, width, height, quality, chroma);
    return {view.begin(), view.end()};
}

std::vector<std::uint8_t> encodePng(std::span<const std::uint8_t> rgba, int width, int height) {
    checkSize(rgba.size(), width, height, 4);
    std::vector<std::uint8_t> bytes;
    auto sink = [](void* ctx, void* data, int size) {
        auto* v = static_cast<std::vector<std::uint8_t>*>(ctx);
        auto* p = static_cast<std::uint8_t*>(data);
        v->insert(v->end(), p, p + size);
    };
    if (!stbi_write_png_to_func(sink, &bytes, width, height, 4, rgba.data(), width * 4))
        throw CodecError("PNG encode failed");
    return bytes;
}

std::vector<std::uint8_t> encodeExr(std::span<const float> rgba, int width, int height,
                                    int originX, int originY) {
    checkSize(rgba.size(), width, height, 4);
    const Imath::V2i origin(originX, originY);
    const Imath::Box2i window(origin, origin + Imath::V2i(width - 1, height - 1));
    Imf::Header header(window, window);
    header.compression() = Imf::ZIP_COMPRESSION;
    const char* names[4] = {"R", "G", "B", "A"};
    Imf::FrameBuffer fb;
    const std::size_t xs = 4 * sizeof(float), ys = xs * static_cast<std::size_t>(width);
    for (int c = 0; c < 4; ++c) {
        header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, rgba.data() + c, window, xs, ys));
    }
    MemOStream os;
    {
        Imf::OutputFile file(os, header);
        file.setFrameBuffer(fb);
        file.writePixels(height);
    }
    return std::move(os.mData);
}

namespace {
void checkDecodeSize(std::int64_t w, std::int64_t h, const char* what) {
    if (w < 1 || h < 1 || w > kMaxDecodeSide || h > kMaxDecodeSide || w * h > kMaxDecodePixels)
        throw CodecError(std::string(what) + " of " + std::to_string(w) + "x" + std::to_string(h) +
                         " is outside the decoder's limits");
}
}  // namespace

DecodedImage decodeJpeg(std::span<const std::uint8_t> bytes) {
    TjHandle h(tjInitDecompress());
    int w = 0, hgt = 0, sub = 0, cs = 0;
    if (tjDecompressHeader3(h.get(), bytes.data(), bytes.size(), &w, &hgt, &sub, &cs) != 0)
        throw CodecError("not a JPEG: " + std::string(tjGetErrorStr2(h.get())));
    checkDecodeSize(w, hgt, "JPEG");
    DecodedImage img{w, hgt, std::vector<std::uint8_t>(std::size_t(w) * hgt * 4), {}};
    if (tjDecompress2(h.get(), bytes.data(), bytes.size(), img.rgba8.data(), w, 0, hgt, TJPF_RGBA,
                      TJFLAG_STOPONWARNING) != 0)
        throw CodecError("JPEG decode failed: " + std::string(tjGetErrorStr2(h.get())));
    return img;
}

DecodedImage decodePng(std::span<const std::uint8_t> bytes) {
    // stb_image reads every format it knows from memory (PNM, BMP, TGA, PSD, HDR, ...); only PNG
    // is meant here, and Debian's stb crashes on some PNM headers (fuzz input "P576 05266
    // 052675"): refuse anything without the PNG signature before stb sees it.
    constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    if (bytes.size() < sizeof kSignature || !std::equal(kSignature, kSignature + 8, bytes.begin()))
        throw CodecError("not a PNG: no PNG signature");
    int w = 0, h = 0, n = 0;
    if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw CodecError("PNG too large");
    if (!stbi_info_from_memory(bytes.data(), static_cast<int>(bytes.size()), &w, &h, &n))
        throw CodecError("not a PNG: " + std::string(stbi_failure_reason()));
    checkDecodeSize(w, h, "PNG");
    stbi_uc* p = stbi_load_from_memory(bytes.data(), static_cast<int>(bytes.size()), &w, &h, &n, 4);
    if (!p) throw CodecError("not a PNG: " + std::string(stbi_failure_reason()));
    DecodedImage img{w, h, std::vector<std::uint8_t>(p, p + std::size_t(w) * h * 4), {}};
    stbi_image_free(p);
    return img;
}

DecodedImage decodeExr(std::span<const std::uint8_t> bytes) {
    MemIStream is(bytes);
    Imf::InputFile file(is);
    auto dw = file.header().dataWindow();
    const std::int64_t w64 = std::int64_t(dw.max.x) - dw.min.x + 1;
    const std::int64_t h64 = std::int64_t(dw.max.y) - dw.min.y + 1;
    checkDecodeSize(w64, h64, "EXR");
    const int w = static_cast<int>(w64), h = static_cast<int>(h64);
    DecodedImage img{w, h, {}, std::vector<float>(std::size_t(w) * h * 4, 0.0f)};
    const char* names[4] = {"R", "G", "B", "A"};
    Imf::FrameBuffer fb;
    const std::size_t xs = 4 * sizeof(float), ys = xs * static_cast<std::size_t>(w);
    // OpenEXR addresses a slice from the data window's origin, which may lie anywhere in int
    // range: Slice::Make offsets the pointer itself (the fuzzer's ChangeBinInt found that a
    // pointer moved here by -min * stride overflows, undefined behaviour).
    for (int c = 0; c < 4; ++c)
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, img.rgba32f.data() + c, dw, xs, ys, 1, 1,
                                             c == 3 ? 1.0 : 0.0));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return img;
}

void writeFile(const std::string& path, std::span<const std::uint8_t> bytes) {
    std::ofstream f(path, std::ios::binary);
    if (!f) throw CodecError("cannot open " + path + " for writing");
    f.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
    if (!f) throw CodecError("write to " + path + " failed");
}

std::vector<std::uint8_t> readFile(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw CodecError("cannot open " + path);
    return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace bodhi::codec
