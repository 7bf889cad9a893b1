#include "server/EncodePool.h"

#include <algorithm>

namespace bodhi::server {

EncodePool::EncodePool(int threads) {
    for (int i = 0; i < std::max(1, threads); ++i) mThreads.emplace_back([this] { run(); });
}

EncodePool::~EncodePool() {
    stop();
}

bool EncodePool::post(EncodeLane lane, std::function<void()> job) {
    {
        std::lock_guard lock(mMutex);
        if (mStop) return false;  // `job` dies with this frame, outside the lock
        mLanes[static_cast<std::size_t>(lane)].push_back(std::move(job));
    }
    mCv.notify_one();
    return true;
}

void EncodePool::stop() {
    std::array<std::deque<std::function<void()>>, 2> dropped;
    {
        std::lock_guard lock(mMutex);
        mStop = true;
        dropped.swap(mLanes);
    }
    mCv.notify_all();
    for (auto& t : mThreads)
        if (t.joinable()) t.join();
    // `dropped` dies here, outside the lock: its captures may own connections.
}

std::size_t EncodePool::queued() const {
    std::lock_guard lock(mMutex);
    return mLanes[0].size() + mLanes[1].size();
}

std::size_t EncodePool::busyOrQueued() const {
    std::lock_guard lock(mMutex);
    return mRunning + mLanes[0].size() + mLanes[1].size();
}

std::uint64_t EncodePool::jobsThrown() const {
    std::lock_guard lock(mMutex);
    return mThrown;
}

void EncodePool::run() {
    for (;;) {
        std::function<void()> job;
        {
            std::unique_lock lock(mMutex);
            mCv.wait(lock, [&] { return mStop || !mLanes[0].empty() || !mLanes[1].empty(); });
            if (mStop) return;
            // Alternate: take from the lane whose turn it is if it has work, else the other.
            std::size_t lane = mNextLane;
            if (mLanes[lane].empty()) lane = 1 - lane;
            job = std::move(mLanes[lane].front());
            mLanes[lane].pop_front();
            mNextLane = 1 - lane;
            ++mRunning;
        }
        try {
            job();
        } catch (...) {
            std::lock_guard lock(mMutex);
            ++mThrown;
        }
        job = nullptr;  // captures (connections, frames) released before the next wait
        std::lock_guard lock(mMutex);
        --mRunning;
    }
}

int defaultEncodeThreads(int ioThreads) {
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    return std::max(1, hw - 1 - std::max(0, ioThreads));
}

}  // namespace bodhi::server
