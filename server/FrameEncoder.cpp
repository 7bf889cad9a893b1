#include "server/FrameEncoder.h"

#include <chrono>

#include "codec/ImageCodec.h"

namespace bodhi::server {

using protocol::Encoder;
using protocol::ImageFormat;

std::span<const std::uint8_t> FrameEncoder::encodeView(const protocol::StageImage& s,
                                                       const protocol::Encoding& enc,
                                                       EncodedStage& e) {
    e.stage = s.stage;
    e.width = s.width;
    e.height = s.height;
    const auto t0 = std::chrono::steady_clock::now();
    // PNG and EXR need a buffer of their own per call; JPEG (the streaming format) reuses one.
    thread_local std::vector<std::uint8_t> owned;
    std::span<const std::uint8_t> bytes;
    if (!s.jpeg.empty()) {
        e.encoder = Encoder::GpuJpeg;
        bytes = s.jpeg;
    } else if (enc.format == ImageFormat::Png) {
        e.encoder = Encoder::Png;
        owned = codec::encodePng(s.pixels(), s.width, s.height);
        bytes = owned;
    } else if (enc.format == ImageFormat::Exr) {
        e.encoder = Encoder::Exr;
        // The raw size differs from the view's only for shadow_moments (its map size).
        owned = s.rawWidth > 0 ? codec::encodeExr(s.rgba32f, s.rawWidth, s.rawHeight)
                               : codec::encodeExr(s.rgba32f, s.width, s.height);
        bytes = owned;
    } else {
        e.encoder = Encoder::TurboJpeg;
        bytes = codec::encodeJpegView(s.pixels(), s.width, s.height, enc.jpegQuality, enc.jpegChroma);
    }
    e.encodeMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    mMetrics.addEncode(e.encoder, e.encodeMs, bytes.size());
    return bytes;
}

std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> FrameEncoder::messages(
    const protocol::FrameImage& image, const protocol::Encoding& enc,
    const protocol::FrameHeader& base, std::size_t& total) {
    std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> out;
    out.reserve(image.stages.size());
    total = 0;
    for (const auto& st : image.stages) {
        EncodedStage e;
        const auto bytes = encodeView(st, enc, e);
        protocol::FrameHeader h = base;
        h.stage = st.stage;
        h.format = enc.format;
        h.stageCount = static_cast<std::uint16_t>(image.stages.size());
        h.width = static_cast<std::uint32_t>(st.width);
        h.height = static_cast<std::uint32_t>(st.height);
        h.encodeMs = static_cast<float>(e.encodeMs);
        auto msg =
            std::make_shared<const std::vector<std::uint8_t>>(protocol::frameMessage(h, bytes));
        total += msg->size();
        out.push_back(std::move(msg));
    }
    return out;
}

}  // namespace bodhi::server
