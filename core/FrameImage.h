#pragma once
// FrameImage: what the renderer hands back for one FrameDesc. Pixels of each asked stage plus the
// GPU time of every pass (timer queries), so each layer above can report where time went.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/Stage.h"

namespace bodhi::core {

/// What turned a stage into the bytes a client got: the renderer's GPU JPEG encoder, or one of
/// the server's CPU encoders.
enum class Encoder : std::uint8_t { GpuJpeg, TurboJpeg, Png, Exr, X264, Nvenc };
inline constexpr std::array<std::string_view, 6> kEncoderNames = {
    "gpu_jpeg", "turbojpeg", "png", "exr", "libx264", "h264_nvenc"};
constexpr std::string_view encoderName(Encoder e) {
    return kEncoderNames[static_cast<std::size_t>(e)];
}

struct StageImage {
    Stage stage = Stage::Final;
    int width = 0;
    int height = 0;
    /// Display view of the stage, sRGB-encoded RGBA8, rows top to bottom. Filled unless the
    /// renderer encoded the stage itself (then `jpeg` holds the file) or lent the pixels.
    std::vector<std::uint8_t> rgba8;
    /// The same pixels, lent by the renderer instead of copied (FrameRenderer::setLendPixels):
    /// width x height x 4 bytes of the renderer's readback memory, which it does not reuse while
    /// this pointer or a copy of it lives. Read them through pixels().
    std::shared_ptr<const std::uint8_t> lentRgba8;
    /// A complete JPEG file from the renderer's GPU encoder at FrameDesc::jpegQuality (only for
    /// the final stage of JPEG frames, when FrameRenderer::setGpuJpeg(true) took effect).
    std::vector<std::uint8_t> jpeg;
    /// Raw stage data, linear RGBA float, rows top to bottom, rawWidth x rawHeight (the frame size
    /// for every stage but shadow_moments, which keeps its shadow-map size). Filled only for EXR.
    std::vector<float> rgba32f;
    int rawWidth = 0;
    int rawHeight = 0;
    /// The final stage of an H.264 frame as the video encoder takes it: NV12 in the layout
    /// codec::yuv::Nv12Layout::of(width, height) gives, converted on the GPU. Owned, or lent like
    /// lentRgba8 (then `nv12` is empty); both empty when the renderer did not convert it (the
    /// server converts the RGBA8 pixels then).
    std::vector<std::uint8_t> nv12;
    std::shared_ptr<const std::uint8_t> lentNv12;
    std::size_t nv12Bytes = 0;  ///< of lentNv12

    /// The RGBA8 pixels, lent or owned (empty for a GPU-encoded stage).
    std::span<const std::uint8_t> pixels() const {
        if (lentRgba8) return {lentRgba8.get(), std::size_t(width) * std::size_t(height) * 4};
        return rgba8;
    }
    /// The NV12 planes, lent or owned (empty when the renderer did not convert the stage).
    std::span<const std::uint8_t> nv12Pixels() const {
        if (lentNv12) return {lentNv12.get(), nv12Bytes};
        return nv12;
    }
};

struct PassTiming {
    std::string name;
    double gpuMs = 0.0;
};

struct FrameImage {
    std::uint64_t frameId = 0;
    std::vector<StageImage> stages;
    std::vector<PassTiming> passes;  ///< in execution order
    /// The frame's GPU time: the sum of its passes when it timed each (FrameDesc::timePasses),
    /// else one span over all of them (which also counts the gaps between passes: a little more).
    double gpuTotalMs = 0.0;
    std::uint64_t triangles = 0;  ///< triangles the G-buffer pass drew (levels of detail applied)
    /// Render-thread wall time spent moving finished pixels (or JPEG bytes) out of the mapped
    /// readback buffers; the GPU-side transfer overlaps the next frame and is not in it.
    double readbackMs = 0.0;
    /// Render-thread wall time of the frame: recording it (submit) plus completing it (poll).
    double cpuMs = 0.0;
    /// Wall time from submit to completion: GPU work, transfers and the wait for poll().
    double latencyMs = 0.0;
    std::string error;  ///< empty on success; the per-frame path reports, never throws

    bool ok() const { return error.empty(); }
};

}  // namespace bodhi::core
