// The reference the Python client's EXR reader is checked against: OpenEXR itself.
//   bodhi_exr_tool decode IN.exr OUT.f32
//       the server's own decoder (codec::decodeExr): int32 width, int32 height, then
//       width x height x RGBA float32, rows top-down, little-endian
//   bodhi_exr_tool rewrite IN.exr OUT.exr COMPRESSION [half]
//       IN's RGBA rewritten by OpenEXR with COMPRESSION (none, rle, zips, zip, piz), as FLOAT
//       channels or, with "half", HALF ones
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <half.h>

#include "codec/ImageCodec.h"

namespace {

int usage() {
    std::fprintf(stderr,
                 "usage: bodhi_exr_tool decode IN.exr OUT.f32\n"
                 "       bodhi_exr_tool rewrite IN.exr OUT.exr none|rle|zips|zip|piz [half]\n");
    return 2;
}

Imf::Compression compression(const std::string& name) {
    if (name == "none") return Imf::NO_COMPRESSION;
    if (name == "rle") return Imf::RLE_COMPRESSION;
    if (name == "zips") return Imf::ZIPS_COMPRESSION;
    if (name == "zip") return Imf::ZIP_COMPRESSION;
    if (name == "piz") return Imf::PIZ_COMPRESSION;
    throw std::runtime_error("unknown compression " + name);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 4) return usage();
    const std::string cmd = argv[1];
    try {
        const auto img = bodhi::codec::decodeExr(bodhi::codec::readFile(argv[2]));
        if (cmd == "decode" && argc == 4) {
            std::ofstream out(argv[3], std::ios::binary);
            const std::int32_t size[2] = {img.width, img.height};
            out.write(reinterpret_cast<const char*>(size), sizeof size);
            out.write(reinterpret_cast<const char*>(img.rgba32f.data()),
                      static_cast<std::streamsize>(img.rgba32f.size() * sizeof(float)));
            return out ? 0 : 1;
        }
        if (cmd == "rewrite" && (argc == 5 || argc == 6)) {
            const bool asHalf = argc == 6 && std::string(argv[5]) == "half";
            const Imath::Box2i window({0, 0}, {img.width - 1, img.height - 1});
            Imf::Header header(window, window);
            header.compression() = compression(argv[4]);
            const char* names[4] = {"R", "G", "B", "A"};
            std::vector<::half> halves(asHalf ? img.rgba32f.size() : 0);
            for (std::size_t i = 0; i < halves.size(); ++i) halves[i] = img.rgba32f[i];
            Imf::FrameBuffer fb;
            const Imf::PixelType type = asHalf ? Imf::HALF : Imf::FLOAT;
            const std::size_t xs = 4 * (asHalf ? sizeof(::half) : sizeof(float));
            const std::size_t ys = xs * static_cast<std::size_t>(img.width);
            for (int c = 0; c < 4; ++c) {
                header.channels().insert(names[c], Imf::Channel(type));
                char* base =
                    asHalf ? reinterpret_cast<char*>(halves.data() + c)
                           : reinterpret_cast<char*>(const_cast<float*>(img.rgba32f.data() + c));
                fb.insert(names[c], Imf::Slice(type, base, xs, ys));
            }
            Imf::OutputFile file(argv[3], header);
            file.setFrameBuffer(fb);
            file.writePixels(img.height);
            return 0;
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bodhi_exr_tool: %s\n", e.what());
        return 1;
    }
    return usage();
}
