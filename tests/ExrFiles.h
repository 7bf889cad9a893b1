#pragma once
// Test helper: EXR files codec::encodeExr would not write (a data window away from the origin),
// written through OpenEXR into memory. Link OpenEXR::OpenEXR.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace bodhi::test {

/// An RGBA float EXR of w x h pixels (`rgba` row-major, 4 floats a pixel) whose data and display
/// windows start at `origin`; OpenEXR accepts origins within +-INT_MAX / 2.
inline std::vector<std::uint8_t> exrAt(Imath::V2i origin, int w, int h,
                                       std::span<const float> rgba) {
    struct Sink : Imf::OStream {
        Sink() : Imf::OStream("memory") {}
        void write(const char c[], int n) override {
            if (bytes.size() < pos + n) bytes.resize(pos + n);
            std::memcpy(bytes.data() + pos, c, n);
            pos += n;
        }
        uint64_t tellp() override { return pos; }
        void seekp(uint64_t p) override { pos = p; }
        std::vector<std::uint8_t> bytes;
        std::size_t pos = 0;
    } sink;
    const Imath::Box2i window(origin, origin + Imath::V2i(w - 1, h - 1));
    Imf::Header header(window, window);
    Imf::FrameBuffer fb;
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
        header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, rgba.data() + c, window, 4 * sizeof(float),
                                             std::size_t(w) * 4 * sizeof(float)));
    }
    {
        Imf::OutputFile file(sink, header);
        file.setFrameBuffer(fb);
        file.writePixels(h);
    }
    return std::move(sink.bytes);
}

}  // namespace bodhi::test
