#pragma once
// Owns whether the CPU video encoders are behind, so that streams code cheaper while they are
// (VideoSettings::economyParams) and return to full quality once they catch up. The render loop
// samples how many encode jobs run or wait for how many threads; a time-weighted mean of it
// over kMeanS decides, with hysteresis (behind once every thread is busy all the time, caught
// up under 0.8 of the threads) and kDwellS between changes, so load near the edge does not flap.
// Waiting jobs alone would not tell: the sessions keep fewer frames in flight once the threads
// are saturated (framesInFlightAllowed), so the queue stays short exactly when they are behind.
// Economy saves about a sixth of each encode, so once economised at 0.8 of the threads, full
// settings would come back under the threshold that economised them. Streams
// switch one at a time (claimSwitch, kSwitchSpacingS apart): each switch re-opens an encoder
// and costs an IDR, and a dozen of them at once would be a burst of large frames on the very
// threads that are behind. Time comes in as arguments; thread-safe.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>

namespace bodhi::server {

class EncoderLoad {
public:
    using Clock = std::chrono::steady_clock;

    /// `jobs` encode jobs run or wait for `threads` threads at `now`.
    void sample(std::size_t jobs, int threads, Clock::time_point now);
    /// Whether streams should code their economy settings.
    bool behind() const;
    /// True (and the spacing starts again) when a stream may switch its settings at `now`.
    bool claimSwitch(Clock::time_point now);
    /// The running and waiting jobs a thread, time-weighted over kMeanS.
    double meanJobsPerThread() const;
    std::uint64_t changes() const;

    static constexpr double kMeanS = 0.5;
    /// Mean jobs a thread: every thread busy (allowing for the moment between one job and
    /// the next).
    static constexpr double kBehindAt = 0.97;
    static constexpr double kCaughtUpAt = 0.8;  ///< under this: caught up
    static constexpr double kDwellS = 2.0;      ///< between two changes of behind()
    static constexpr double kSwitchSpacingS = 0.1;

private:
    mutable std::mutex mMutex;
    double mMean = 0.0;
    bool mBehind = false;
    std::uint64_t mChanges = 0;
    std::optional<Clock::time_point> mLastSample, mLastChange, mLastSwitch;
};

}  // namespace bodhi::server
