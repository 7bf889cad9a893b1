#pragma once
// FrameImage: what the renderer hands back for one FrameDesc. Pixels of each asked stage plus the
// GPU time of every pass (timer queries), so each layer above can report where time went.
#include <cstdint>
#include <string>
#include <vector>

#include "protocol/Stage.h"

namespace bodhi::protocol {

struct StageImage {
    Stage stage = Stage::Final;
    int width = 0;
    int height = 0;
    /// Display view of the stage, sRGB-encoded RGBA8, rows top to bottom. Always filled.
    std::vector<std::uint8_t> rgba8;
    /// Raw stage data, linear RGBA float, rows top to bottom, rawWidth x rawHeight (the frame size
    /// for every stage but shadow_moments, which keeps its shadow-map size). Filled only for EXR.
    std::vector<float> rgba32f;
    int rawWidth = 0;
    int rawHeight = 0;
};

struct PassTiming {
    std::string name;
    double gpuMs = 0.0;
};

struct FrameImage {
    std::uint64_t frameId = 0;
    std::vector<StageImage> stages;
    std::vector<PassTiming> passes;  ///< in execution order
    double gpuTotalMs = 0.0;
    std::uint64_t triangles = 0;  ///< triangles the G-buffer pass drew (levels of detail applied)
    double readbackMs = 0.0;  ///< wall time of pixel transfers to the CPU
    double cpuMs = 0.0;       ///< wall time of the whole render() call
    std::string error;        ///< empty on success; the per-frame path reports, never throws

    bool ok() const { return error.empty(); }
};

}  // namespace bodhi::protocol
