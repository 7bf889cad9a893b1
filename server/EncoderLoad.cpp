#include "server/EncoderLoad.h"

#include <algorithm>
#include <cmath>

namespace bodhi::server {

void EncoderLoad::sample(std::size_t jobs, int threads, Clock::time_point now) {
    std::lock_guard lock(mMutex);
    const double perThread = double(jobs) / double(std::max(threads, 1));
    if (mLastSample) {
        const double dt = std::max(0.0, std::chrono::duration<double>(now - *mLastSample).count());
        mMean += (perThread - mMean) * (1.0 - std::exp(-dt / kMeanS));
    }
    mLastSample = now;
    const bool dwelt =
        !mLastChange || std::chrono::duration<double>(now - *mLastChange).count() >= kDwellS;
    const bool next = mBehind ? mMean >= kCaughtUpAt : mMean >= kBehindAt;
    if (next != mBehind && dwelt) {
        mBehind = next;
        mLastChange = now;
        ++mChanges;
    }
}

bool EncoderLoad::behind() const {
    std::lock_guard lock(mMutex);
    return mBehind;
}

bool EncoderLoad::claimSwitch(Clock::time_point now) {
    std::lock_guard lock(mMutex);
    if (mLastSwitch && std::chrono::duration<double>(now - *mLastSwitch).count() < kSwitchSpacingS)
        return false;
    mLastSwitch = now;
    return true;
}

double EncoderLoad::meanJobsPerThread() const {
    std::lock_guard lock(mMutex);
    return mMean;
}

std::uint64_t EncoderLoad::changes() const {
    std::lock_guard lock(mMutex);
    return mChanges;
}

}  // namespace bodhi::server
