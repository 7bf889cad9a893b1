#include "accuracy/ImageFiles.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "codec/ImageCodec.h"

namespace bodhi::accuracy {

void writeExr(const std::string& path, const Image& img) {
    std::vector<float> rgba(img.pixels() * 4, 1.0f);
    for (std::size_t p = 0; p < img.pixels(); ++p)
        for (int c = 0; c < 3; ++c)
            rgba[p * 4 + c] = img.data[p * img.channels + (img.channels == 1 ? 0 : c)];
    codec::writeFile(path, codec::encodeExr(rgba, img.width, img.height));
}

void writePng(const std::string& path, const Image& img) {
    std::vector<std::uint8_t> rgba(img.pixels() * 4, 255);
    for (std::size_t p = 0; p < img.pixels(); ++p)
        for (int c = 0; c < 3; ++c) {
            float v =
                std::clamp(img.data[p * img.channels + (img.channels == 1 ? 0 : c)], 0.0f, 1.0f);
            rgba[p * 4 + c] = std::uint8_t(std::lround(v * 255.0f));
        }
    codec::writeFile(path, codec::encodePng(rgba, img.width, img.height));
}

Image readDisplayImage(const std::string& path, int jpegQuality) {
    const std::vector<std::uint8_t> bytes = codec::readFile(path);
    const bool png = bytes.size() >= 8 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' &&
                     bytes[3] == 'G';
    const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
    if (!png && !jpeg) throw std::runtime_error(path + ": not a PNG or JPEG file");
    codec::DecodedImage d;
    try {
        d = png ? codec::decodePng(bytes) : codec::decodeJpeg(bytes);
        if (jpegQuality > 0)
            d = codec::decodeJpeg(codec::encodeJpeg(d.rgba8, d.width, d.height, jpegQuality));
    } catch (const codec::CodecError& e) {
        throw std::runtime_error(path + ": " + e.what());
    }
    return rgb8ToImage(d.rgba8, d.width, d.height);
}

}  // namespace bodhi::accuracy
