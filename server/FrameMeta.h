#pragma once
// What a client is told about one rendered stage, REST or stream alike. A REST render sends it as
// X-Bodhi-* headers (restHeaders), a WebSocket stream as the binary frame header (frameHeader,
// protocol/Stream.h); both derive from one FrameMeta, and the facts both carry are listed once
// (kSharedTimings), so a timing added there reaches both.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/AutoQualityTable.h"
#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "protocol/Stream.h"

namespace bodhi::server {

struct FrameMeta {
    // Of the frame (FrameImage), both serialisations.
    std::uint64_t frameId = 0;
    double gpuMs = 0.0;        ///< the sum of the frame's pass timings
    double readbackMs = 0.0;   ///< GPU -> CPU pixel transfer
    double renderCpuMs = 0.0;  ///< wall time of the render call on the render thread
    // Of the stage, both serialisations.
    core::Stage stage = core::Stage::Final;
    double encodeMs = 0.0;

    // REST only (the stream's clients read the passes from the stats message).
    std::string passTimes;  ///< protocol::passTimesHeader
    double latencyMs = 0.0;
    double predictedMs = 0.0;
    core::Encoder encoder = core::Encoder::TurboJpeg;
    /// quality=auto: "auto" or "request", the knobs applied, the table's fallback note and the
    /// size whose entry chose them (both empty when not auto or not needed).
    std::string qualityMode = "request", qualitySettings, qualityNote, qualityMeasured;

    // Stream only (a REST answer has them as Content-Type and in the image itself).
    std::uint64_t inputSeq = 0;
    core::ImageFormat format = core::ImageFormat::Jpeg;
    std::uint16_t stageCount = 1;
    std::uint32_t width = 0, height = 0;
    std::uint64_t serverTimeUs = 0;
    bool video = false, key = true;  ///< a video access unit; decodable alone
    std::uint32_t bitrateKbps = 0;

    /// Sets the frame facts from `image` (id, timings, passes); the stage's and the request's
    /// are the caller's.
    void setFrame(const core::FrameImage& image);
    /// Sets the request facts of an admitted REST desc: its (first) stage and, for
    /// quality=auto, what `table` chose.
    void setRequest(const core::FrameDesc& desc, const core::AutoQualityTable& table);
};

/// A timing both serialisations carry: its REST header and its field of the frame header.
struct SharedTiming {
    std::string_view header;
    double FrameMeta::*meta;
    float protocol::FrameHeader::*field;
};
inline constexpr std::array<SharedTiming, 4> kSharedTimings = {{
    {"X-Bodhi-Gpu-Total-Ms", &FrameMeta::gpuMs, &protocol::FrameHeader::gpuMs},
    {"X-Bodhi-Readback-Ms", &FrameMeta::readbackMs, &protocol::FrameHeader::readbackMs},
    {"X-Bodhi-Render-Ms", &FrameMeta::renderCpuMs, &protocol::FrameHeader::renderCpuMs},
    {"X-Bodhi-Encode-Ms", &FrameMeta::encodeMs, &protocol::FrameHeader::encodeMs},
}};

/// The X-Bodhi-* headers of a REST render (openapi.yaml); milliseconds with three decimals.
std::vector<std::pair<std::string, std::string>> restHeaders(const FrameMeta& m);
/// The binary frame header of a stream message (payloadSize is set by protocol::frameMessage,
/// the input path by the socket that sends it).
protocol::FrameHeader frameHeader(const FrameMeta& m);

}  // namespace bodhi::server
