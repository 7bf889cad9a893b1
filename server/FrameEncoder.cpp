#include "server/FrameEncoder.h"

#include <chrono>

#include "codec/ImageCodec.h"

namespace bodhi::server {

using core::Encoder;
using core::ImageFormat;

std::span<const std::uint8_t> FrameEncoder::encodeView(const core::StageImage& s,
                                                       const core::Encoding& enc,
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
    count(e.encoder, double(s.width) * s.height, e.encodeMs, bytes.size());
    return bytes;
}

std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> FrameEncoder::messages(
    const core::FrameImage& image, const core::Encoding& enc, const FrameMeta& base,
    std::size_t& total, std::vector<core::ImageFormat>& formats,
    const VideoStream::Unit* video) {
    std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> out;
    out.reserve(image.stages.size());
    formats.clear();
    total = 0;
    // A video frame's other stages are pictures of their own: JPEG at the session's quality.
    core::Encoding images = enc;
    if (core::isVideo(enc.format)) images.format = ImageFormat::Jpeg;
    for (const auto& st : image.stages) {
        FrameMeta m = base;
        m.stage = st.stage;
        m.stageCount = static_cast<std::uint16_t>(image.stages.size());
        m.width = static_cast<std::uint32_t>(st.width);
        m.height = static_cast<std::uint32_t>(st.height);
        std::shared_ptr<const std::vector<std::uint8_t>> msg;
        if (video && st.stage == core::Stage::Final) {
            m.format = ImageFormat::H264;
            m.video = true;
            m.key = video->key;
            m.bitrateKbps = static_cast<std::uint32_t>(video->bitrateKbps);
            m.encodeMs = video->encodeMs;
            m.encoder = video->encoder;
            count(m.encoder, double(st.width) * st.height, video->encodeMs, video->bytes.size());
            msg = std::make_shared<const std::vector<std::uint8_t>>(
                protocol::frameMessage(frameHeader(m), video->bytes));
        } else {
            EncodedStage e;
            const auto bytes = encodeView(st, images, e);
            m.format = images.format;
            m.encodeMs = e.encodeMs;
            m.encoder = e.encoder;
            msg = std::make_shared<const std::vector<std::uint8_t>>(
                protocol::frameMessage(frameHeader(m), bytes));
        }
        formats.push_back(m.format);
        total += msg->size();
        out.push_back(std::move(msg));
    }
    return out;
}

void FrameEncoder::count(core::Encoder encoder, double pixels, double ms, std::size_t bytes) {
    if (mMetrics) mMetrics->addEncode(encoder, ms, bytes);
    if (mCost) mCost->observeEncode(encoder, pixels, ms);
}

}  // namespace bodhi::server
