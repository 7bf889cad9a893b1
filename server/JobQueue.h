#pragma once
// The stateless (REST) renders waiting for the render thread. Cheapest first, less the time each
// has waited: a job predicted at T ms goes ahead of every cheaper job that arrives once it has
// waited about T ms, so a small render does not wait behind a large one and none starves. Not
// thread-safe: RenderService holds its lock around every call.
#include <chrono>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "server/FrameEncoder.h"

namespace bodhi::server {

/// What a stateless (REST) render hands back, on an encode thread.
struct RenderResult {
    /// Timings, passes and frame id; its pixels are already released.
    std::shared_ptr<const core::FrameImage> image;
    EncodedStage encoded;      ///< the desc's one stage
    std::string bytes;         ///< its encoded file
    std::exception_ptr error;  ///< set (an ApiError) when the render or the encode failed
};

struct RenderJob {
    using Clock = std::chrono::steady_clock;
    core::FrameDesc desc;
    std::function<void(RenderResult)> done;
    std::function<bool()> clientGone;  ///< null: never asked
    double predictedMs = 0.0;
    Clock::time_point queuedAt{};
};

class JobQueue {
public:
    void push(RenderJob job) { mJobs.push_back(std::move(job)); }
    bool empty() const { return mJobs.empty(); }
    std::size_t size() const { return mJobs.size(); }
    /// Removes and returns the jobs whose client went away (RenderJob::clientGone).
    std::vector<RenderJob> takeGone();
    /// Removes and returns the job to render next; nullopt when none is queued.
    std::optional<RenderJob> takeNext(RenderJob::Clock::time_point now);
    /// Removes and returns every job (the server stops).
    std::vector<RenderJob> takeAll();

private:
    std::deque<RenderJob> mJobs;
};

/// Answers each of `jobs` with `error` (ignoring what a completion throws).
void answerAll(std::vector<RenderJob>& jobs, std::exception_ptr error);

}  // namespace bodhi::server
