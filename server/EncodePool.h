#pragma once
// A fixed thread pool for image encoding, so JPEG never runs on the render thread (which would
// stall the GPU) or on an I/O thread (which would stall every socket it serves). Two lanes, REST
// renders and session frames, taken in turn when both wait: a burst of one cannot starve the other.
#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace bodhi::server {

enum class EncodeLane : std::uint8_t { Rest, Session };

class EncodePool {
public:
    /// threads >= 1.
    explicit EncodePool(int threads);
    ~EncodePool();
    EncodePool(const EncodePool&) = delete;
    EncodePool& operator=(const EncodePool&) = delete;

    /// Queues `job` on `lane`. Returns false, and drops the job unrun (destroying it on this
    /// thread), once stop() has begun: the caller must answer its client itself. Jobs must not
    /// throw; one that does is caught and counted, never allowed to end a thread.
    bool post(EncodeLane lane, std::function<void()> job);
    /// Finishes the running jobs, drops the queued ones, joins. Idempotent.
    void stop();
    std::size_t queued() const;
    /// Jobs running and waiting.
    std::size_t busyOrQueued() const;
    int threads() const { return static_cast<int>(mThreads.size()); }
    std::uint64_t jobsThrown() const;

private:
    void run();
    mutable std::mutex mMutex;
    std::condition_variable mCv;
    std::array<std::deque<std::function<void()>>, 2> mLanes;
    std::size_t mNextLane = 0;  ///< the lane served first when both have work
    std::uint64_t mThrown = 0;
    std::size_t mRunning = 0;
    std::vector<std::thread> mThreads;
    bool mStop = false;
};

/// Encode threads when none is configured: the hardware threads less the render thread and the
/// network threads, at least one.
int defaultEncodeThreads(int ioThreads);

}  // namespace bodhi::server
