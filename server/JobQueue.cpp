#include "server/JobQueue.h"

#include <iterator>
#include <utility>

namespace bodhi::server {

std::vector<RenderJob> JobQueue::takeGone() {
    std::vector<RenderJob> gone;
    for (auto it = mJobs.begin(); it != mJobs.end();) {
        if (it->clientGone && it->clientGone()) {
            gone.push_back(std::move(*it));
            it = mJobs.erase(it);
        } else {
            ++it;
        }
    }
    return gone;
}

std::optional<RenderJob> JobQueue::takeNext(RenderJob::Clock::time_point now) {
    auto best = mJobs.end();
    double bestKey = 0.0;
    for (auto it = mJobs.begin(); it != mJobs.end(); ++it) {
        const double key =
            it->predictedMs - std::chrono::duration<double, std::milli>(now - it->queuedAt).count();
        if (best == mJobs.end() || key < bestKey) best = it, bestKey = key;
    }
    if (best == mJobs.end()) return std::nullopt;
    RenderJob out = std::move(*best);
    mJobs.erase(best);
    return out;
}

std::vector<RenderJob> JobQueue::takeAll() {
    std::vector<RenderJob> all(std::make_move_iterator(mJobs.begin()),
                               std::make_move_iterator(mJobs.end()));
    mJobs.clear();
    return all;
}

void answerAll(std::vector<RenderJob>& jobs, std::exception_ptr error) {
    for (auto& job : jobs) {
        RenderResult r;
        r.error = error;
        try {
            job.done(std::move(r));
        } catch (...) {
            // A completion reports its own errors; it must not stop the others being answered.
        }
    }
}

}  // namespace bodhi::server
