#pragma once
// The one frame encoder behind REST renders and session streams: turns a rendered frame's
// stages into the bytes a client gets, taking the renderer's GPU JPEG as it is and encoding the
// rest on the calling (pool) thread with TurboJPEG, PNG or EXR. Times and counts each stage by
// the encoder that made it (Metrics), so /metrics and /api/v1/info tell which one each frame used.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "protocol/Stream.h"
#include "server/FrameMeta.h"
#include "server/Metrics.h"
#include "server/RenderCost.h"
#include "server/VideoStream.h"

namespace bodhi::server {

struct EncodedStage {
    core::Stage stage = core::Stage::Final;
    core::Encoder encoder = core::Encoder::TurboJpeg;
    int width = 0;
    int height = 0;
    double encodeMs = 0.0;
};

class FrameEncoder {
public:
    /// `metrics`, when given, counts every stage encoded; `cost` learns each encoder's time per
    /// pixel from them.
    explicit FrameEncoder(Metrics* metrics = nullptr, RenderCostModel* cost = nullptr)
        : mMetrics(metrics), mCost(cost) {}

    /// Encodes `stage` as `enc` says; `sink(bytes)` receives a view valid only during the call
    /// (it points into this thread's reused buffer or into the stage). Throws codec::CodecError.
    template <class Sink>
    EncodedStage encode(const core::StageImage& stage, const core::Encoding& enc,
                        Sink&& sink) {
        EncodedStage e;
        const auto bytes = encodeView(stage, enc, e);
        sink(bytes);
        return e;
    }

    /// One binary WebSocket message per stage of `image`: the frame header (frameHeader) of
    /// `base` (the frame's and the request's facts) with the stage's, and the encoded stage. For a
    /// video frame (enc.format h264) the final stage is `video`, coded by the session's
    /// VideoStream, and the other stages are JPEG. `formats` receives each message's format.
    std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> messages(
        const core::FrameImage& image, const core::Encoding& enc, const FrameMeta& base,
        std::size_t& bytes, std::vector<core::ImageFormat>& formats,
        const VideoStream::Unit* video = nullptr);

private:
    std::span<const std::uint8_t> encodeView(const core::StageImage& stage,
                                             const core::Encoding& enc, EncodedStage& e);
    void count(core::Encoder encoder, double pixels, double ms, std::size_t bytes);
    Metrics* mMetrics;
    RenderCostModel* mCost;
};

}  // namespace bodhi::server
