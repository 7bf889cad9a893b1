#pragma once
// When the idle render thread should hand the allocator's free memory back to the system
// (malloc_trim). A CPU renderer frees a large frame's targets and readback buffers as smaller
// frames follow, but glibc keeps the pages: after a frame of kTrimPixels or more, a trim is due
// once kTrimAfterFrames frames a quarter its size or smaller followed it (each of the renderer's
// readback slots has shrunk by then), or kTrimIdle passed without a frame. Render thread only.
#include <algorithm>
#include <chrono>

#include "core/FrameDesc.h"

namespace bodhi::server {

class MemoryTrim {
public:
    using Clock = std::chrono::steady_clock;
    static constexpr double kTrimPixels = 1 << 18;
    static constexpr auto kTrimIdle = std::chrono::seconds(2);
    static constexpr int kTrimAfterFrames = 3;

    /// Pixels a frame of `desc` renders: every stage, supersampled.
    static double pixelsOf(const core::FrameDesc& desc);
    void frameRendered(double pixels, Clock::time_point at);
    /// Whether a trim is due now (and, if so, starts counting afresh); else `wake` is moved to
    /// when it will be, if it will be.
    bool due(Clock::time_point now, Clock::time_point& wake);

private:
    double mLargestPixels = 0.0;  ///< rendered since the last trim
    int mSmallerSince = 0;        ///< frames a quarter of that or smaller since it
    Clock::time_point mLastFrameAt{};
};

}  // namespace bodhi::server
