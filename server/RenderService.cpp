// RenderService's render thread: start and stop, drain, the REST job queue's intake, and the
// loop that alternates between queued jobs and due sessions. The session store is in
// RenderServiceSessions.cpp, the frame path in RenderServiceFrames.cpp.
#include "server/RenderService.h"

#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <future>
#include <random>
#include <stdexcept>
#include <utility>

#include "core/Paths.h"
#include "protocol/AutoQualityJson.h"
#include "server/Http.h"

namespace bodhi::server {

using core::FrameDesc;
using core::FrameImage;

RenderService::RenderService(const ServerConfig& config, RendererFactory factory, Metrics& metrics,
                             EncodePool& pool)
    : mConfig(config),
      mFactory(std::move(factory)),
      mMetrics(metrics),
      mPool(pool),
      mEncoder(&metrics, &mCost),
      mRestHooks(hooks(EncodeLane::Rest)),
      mSessionHooks(hooks(EncodeLane::Session)),
      mAutoQuality(protocol::loadAutoQualityTable(
          config.autoQualityFile.empty()
              ? core::defaultAutoQualityPath(core::dataDir(config.dataDir))
              : config.autoQualityFile)) {
    if (!mAutoQuality.loaded())
        std::fprintf(stderr, "bodhi serve: quality=auto disabled: %s\n",
                     mAutoQuality.error().c_str());
    std::random_device rd;
    mIdSalt = (std::uint64_t(rd()) << 32) ^ rd();
}

RenderService::~RenderService() {
    stop();
}

void RenderService::start() {
    std::promise<void> ready;
    auto started = ready.get_future();
    mThread = std::thread([this, &ready] {
        // The GL context belongs to the thread that creates it: the factory runs here, and so
        // does every render() and the renderer's destruction.
        try {
            mRenderer = mFactory(mConfig);
            if (!mRenderer) throw std::runtime_error("renderer factory returned null");
            mGpuJpeg = mConfig.gpuJpeg && mRenderer->setGpuJpeg(true);
            // Stages read back reach the encoders without a copy on this thread.
            mRenderer->setLendPixels(true);
            mInfo = mRenderer->info();
        } catch (...) {
            mRenderer.reset();
            ready.set_exception(std::current_exception());
            return;
        }
        {
            std::lock_guard lock(mMutex);
            mRunning = true;
        }
        ready.set_value();
        loop();
        mRenderer.reset();
    });
    try {
        started.get();
    } catch (...) {
        mThread.join();
        throw;
    }
}

void RenderService::stop() {
    std::vector<std::shared_ptr<FrameSink>> ended;
    {
        std::lock_guard lock(mMutex);
        mStop = true;
        for (auto& [id, s] : mSessions)
            for (auto& w : s->sinks)
                if (auto sink = w.lock()) ended.push_back(std::move(sink));
        mSessions.clear();
    }
    mCv.notify_all();
    if (mThread.joinable()) mThread.join();
    std::vector<Job> dropped;
    {
        std::lock_guard lock(mMutex);
        dropped = mJobs.takeAll();
        mRunning = false;
    }
    // Every accepted render gets an answer: still queued means "not rendered" (503).
    answerAll(dropped,
              std::make_exception_ptr(ApiError(503, "shutting_down",
                                               "the server stopped before rendering this", {}, 5)));
    for (auto& sink : ended) sink->sessionEnded();
}

void RenderService::beginDrain() {
    std::lock_guard lock(mMutex);
    mDraining = true;
}

bool RenderService::draining() const {
    std::lock_guard lock(mMutex);
    return mDraining;
}

bool RenderService::jobsIdle() const {
    std::lock_guard lock(mMutex);
    return mJobs.empty() && mJobsInFlight == 0;
}

bool RenderService::running() const {
    std::lock_guard lock(mMutex);
    return mRunning && !mStop;
}

FrameDesc RenderService::admit(const FrameDesc& desc) const {
    return FrameLimits{mConfig, mInfo, mAutoQuality, mCost}.admit(desc);
}

void RenderService::renderOnce(FrameDesc desc, std::function<bool()> clientGone, RenderDone done) {
    const double predictedMs = mCost.predict(desc).totalMs();
    {
        std::lock_guard lock(mMutex);
        if (mStop || !mRunning) throw ApiError(503, "unavailable", "renderer not running", {}, 1);
        if (mDraining) throw ApiError(503, "shutting_down", "the server is shutting down", {}, 5);
        if (mJobs.size() >= static_cast<std::size_t>(mConfig.maxRenderQueue))
            throw ApiError(503, "busy", "render queue full", {}, 1);
        mJobs.push(
            {std::move(desc), std::move(done), std::move(clientGone), predictedMs, Clock::now()});
    }
    mCv.notify_all();
}

void RenderService::wake() {
    // The mailbox flag is not guarded by mMutex: taking the lock orders this notify after the
    // render thread's check-then-wait, so the wakeup cannot fall between the two and be lost.
    { std::lock_guard lock(mMutex); }
    mCv.notify_all();
}

namespace {
// With frames on the GPU and nothing to submit, the render thread sleeps in the fence wait this
// long at a time, so new input is picked up within it.
constexpr double kPollWaitMs = 0.5;
}  // namespace

void RenderService::loop() {
    std::unique_lock lock(mMutex);
    auto nextExpiry = Clock::now();
    while (!mStop) {
        // Finished frames first: their callbacks take mMutex themselves.
        lock.unlock();
        mRenderer->poll(0.0);
        lock.lock();
        if (mStop) break;
        const auto now = Clock::now();
        if (now >= nextExpiry) {
            expireIdle(now);
            nextExpiry = now + std::chrono::seconds(1);
        }
        for (std::uint64_t id : std::exchange(mDroppedHistories, {})) mRenderer->dropHistory(id);
        auto wakeAt = nextExpiry;
        mEncoderLoad.sample(mPool.busyOrQueued(), mPool.threads(), now);
        mMetrics.videoEncodersBehind = mEncoderLoad.behind() ? 1 : 0;
        const std::size_t inFlight = mRenderer->framesInFlight();
        if (inFlight < mRenderer->maxFramesInFlight()) {
            std::shared_ptr<Session> due;
            // Alternate between stateless jobs and sessions so neither kind starves the other.
            bool refined = false;
            if (mJobs.empty() || !mPreferJob) {
                auto [session, refinement] =
                    pickDueSession(mSessions, mLastSession, now, wakeAt,
                                   [this](const FrameDesc& d) { return refinedFits(d); },
                                   framesInFlightAllowed(mPool.queued(), mPool.threads()));
                due = std::move(session);
                refined = refinement;
            }
            if (refined && !mJobs.empty()) due = nullptr;  // a REST render before a refinement
            if (!due && !mJobs.empty()) {
                Job job;
                const bool picked = pickJob(now, job, lock);
                mPreferJob = false;
                if (picked) {
                    lock.unlock();
                    submitJob(std::move(job));
                    lock.lock();
                }
                continue;
            }
            if (due) {
                mPreferJob = true;
                renderSession(due, refined, lock);
                continue;
            }
        }
        if (inFlight > 0) {
            lock.unlock();
            mRenderer->poll(kPollWaitMs);
            lock.lock();
            continue;
        }
        if (mTrim.due(now, wakeAt)) {
            lock.unlock();
            ::malloc_trim(0);
            lock.lock();
            continue;
        }
        mCv.wait_until(lock, wakeAt);
    }
    lock.unlock();
    // Frames still on the GPU complete (their encodes are dropped by the stopping pool).
    while (mRenderer->framesInFlight() > 0) mRenderer->poll(1000.0);
    lock.lock();
}

bool RenderService::pickJob(Clock::time_point now, Job& out, std::unique_lock<std::mutex>& lock) {
    // Jobs whose client hung up are answered (nobody reads it) and never rendered. The probe
    // is a non-blocking peek at the socket, as nginx tests a client for 499.
    std::vector<Job> gone = mJobs.takeGone();
    std::optional<Job> next = mJobs.takeNext(now);
    if (!gone.empty()) {
        mMetrics.rendersAbandoned += gone.size();
        ++mJobsInFlight;  // answered outside the lock: a drain must still wait for them
        lock.unlock();
        answerAll(gone,
                  std::make_exception_ptr(ApiError(
                      499, "client_gone", "the client closed its connection before rendering")));
        lock.lock();
        --mJobsInFlight;
    }
    if (!next) return false;
    out = std::move(*next);
    return true;
}

}  // namespace bodhi::server
