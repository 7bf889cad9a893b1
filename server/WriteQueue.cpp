#include "server/WriteQueue.h"

namespace bodhi::server {

bool WriteQueue::pushText(std::string text) {
    if (mTexts.size() >= kMaxTexts) return false;
    mTexts.push_back(std::move(text));
    return true;
}

std::optional<std::string> WriteQueue::popText() {
    if (mTexts.empty()) return std::nullopt;
    std::string t = std::move(mTexts.front());
    mTexts.pop_front();
    return t;
}

WriteQueue::Offered WriteQueue::offer(Frame frame, Clock::time_point now) {
    Offered o;
    const bool undecodable = frame->video && !frame->key && mAwaitKey;
    if (frame->frameId <= mLastFrameId || undecodable) {
        if (undecodable) {
            ++mVideoSkipped;
            o.askKey = !mKeyAsked;
            mKeyAsked = true;
        }
        return o;
    }
    mLastFrameId = frame->frameId;
    if (frame->key) mAwaitKey = mKeyAsked = false;
    // Latest wins: unsent pictures are dropped, never queued behind a new one. A video unit
    // needs every unit before it, so it queues behind them instead, unless it is a key frame
    // (nothing before it is needed) or the queue shows the client is not reading.
    const bool keepQueue = frame->video && !frame->key && mMailbox.size() < kMaxVideo;
    if (!keepQueue) o.dropped = dropAll();
    if (frame->video && !frame->key && !keepQueue) {
        mAwaitKey = true;
        mKeyAsked = true;
        ++mVideoSkipped;
        o.askKey = true;
        return o;
    }
    mMailbox.push_back({std::move(frame), now});
    o.queued = true;
    return o;
}

WriteQueue::Queued WriteQueue::take() {
    Queued q = std::move(mMailbox.front());
    mMailbox.pop_front();
    return q;
}

std::vector<WriteQueue::Frame> WriteQueue::dropAll() {
    std::vector<Frame> frames;
    for (auto& q : mMailbox) frames.push_back(std::move(q.frame));
    mMailbox.clear();
    return frames;
}

std::vector<WriteQueue::Frame> WriteQueue::clear() {
    mTexts.clear();
    return dropAll();
}

}  // namespace bodhi::server
