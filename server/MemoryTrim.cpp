#include "server/MemoryTrim.h"

#include <cmath>

namespace bodhi::server {

double MemoryTrim::pixelsOf(const core::FrameDesc& desc) {
    return double(desc.width) * desc.height * std::pow(std::max(desc.quality.supersample, 1), 2) *
           std::max<double>(1, double(desc.stages.size()));
}

void MemoryTrim::frameRendered(double pixels, Clock::time_point at) {
    if (pixels >= mLargestPixels) {
        mLargestPixels = pixels;
        mSmallerSince = 0;
    } else if (4.0 * pixels <= mLargestPixels) {
        ++mSmallerSince;
    }
    mLastFrameAt = at;
}

bool MemoryTrim::due(Clock::time_point now, Clock::time_point& wake) {
    if (mLargestPixels < kTrimPixels) return false;
    const auto at = mLastFrameAt + kTrimIdle;
    if (mSmallerSince < kTrimAfterFrames && now < at) {
        wake = std::min(wake, at);
        return false;
    }
    *this = {};
    return true;
}

}  // namespace bodhi::server
