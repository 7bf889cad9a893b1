// RenderService's session store: sessions created, patched, watched and ended (on I/O threads,
// under the service's lock), and expired when idle (render thread).
#include <algorithm>
#include <cstdio>
#include <random>

#include "protocol/Json.h"
#include "server/Http.h"
#include "server/RenderService.h"

namespace bodhi::server {

using core::FrameDesc;

std::string RenderService::newId() {
    // Unguessable enough that one client cannot stumble onto another's session by counting.
    std::mt19937_64 rng(mIdSalt ^ (++mIdCounter * 0x9e3779b97f4a7c15ull) ^
                        static_cast<std::uint64_t>(Clock::now().time_since_epoch().count()));
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
    return mConfig.sessionPrefix.empty() ? std::string(buf) : mConfig.sessionPrefix + "-" + buf;
}

SessionInfo RenderService::createSession(const nlohmann::json* descPatch,
                                         protocol::StreamSettings stream, const FrameSink* owner,
                                         const std::string& ownerId) {
    FrameDesc desc;
    if (descPatch) protocol::applyPatch(desc, *descPatch);
    FrameDesc applied = admit(desc);
    std::lock_guard lock(mMutex);
    if (mDraining) throw ApiError(503, "shutting_down", "the server is shutting down", {}, 5);
    if (mSessions.size() >= static_cast<std::size_t>(mConfig.maxSessions))
        throw ApiError(503, "too_many_sessions",
                       "session limit of " + std::to_string(mConfig.maxSessions) + " reached", {},
                       5);
    if (!mConfig.tokens.empty()) {
        // One token cannot take every session of the server.
        const auto mine = std::count_if(mSessions.begin(), mSessions.end(), [&](const auto& kv) {
            return kv.second->ownerId == ownerId;
        });
        if (mine >= mConfig.maxSessionsPerToken)
            throw ApiError(429, "too_many_sessions",
                           "this token already holds " + std::to_string(mine) +
                               " sessions, the limit (--max-sessions-per-token)",
                           {}, 5);
    }
    auto s = std::make_shared<Session>();
    s->id = newId();
    s->desc = std::move(desc);
    s->applied = std::move(applied);
    s->applied.historyId = mNextHistoryId++;
    s->stream = stream;
    s->owner = owner;
    s->ownerId = ownerId;
    s->lastActive = Clock::now();
    if (owner)
        s->holdUntil = s->lastActive + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double, std::milli>(
                                               kFirstMessageWaitMs));
    mSessions[s->id] = s;
    return snapshot(*s);
}

std::optional<SessionInfo> RenderService::session(const std::string& id) const {
    std::lock_guard lock(mMutex);
    auto it = mSessions.find(id);
    if (it == mSessions.end()) return std::nullopt;
    return snapshot(*it->second);
}

std::vector<SessionInfo> RenderService::sessions() const {
    std::lock_guard lock(mMutex);
    std::vector<SessionInfo> out;
    for (const auto& [id, s] : mSessions) out.push_back(snapshot(*s));
    return out;
}

std::size_t RenderService::sessionCount() const {
    std::lock_guard lock(mMutex);
    return mSessions.size();
}

SessionInfo RenderService::updateSession(const std::string& id, const nlohmann::json* descPatch,
                                         const protocol::StreamSettingsPatch& stream,
                                         std::optional<std::uint64_t> seq,
                                         std::optional<InputArrival> arrival, bool cut) {
    std::unique_lock lock(mMutex);
    auto it = mSessions.find(id);
    if (it == mSessions.end()) throw ApiError(404, "unknown_session", "no session '" + id + "'");
    Session& s = *it->second;
    s.holdUntil = {};  // the client has spoken: no more waiting for it
    FrameDesc next = s.desc;
    FrameDesc applied = s.applied;
    if (descPatch) {
        // Validation is pure CPU work on a small document: fine under the lock, and it keeps
        // two concurrent patches from both starting from the same old desc.
        protocol::applyPatch(next, *descPatch);
        applied = admit(next);
        applied.historyId = s.applied.historyId;
    }
    // A socket that watched images has no picture to predict from: video starts with an IDR.
    if (s.video && core::isVideo(next.format) && !core::isVideo(s.desc.format))
        s.video->requestKey();
    if (core::isVideo(next.format) != core::isVideo(s.desc.format)) {
        s.adapt = RateAdapter{};
        ++s.adaptEpoch;
    }
    s.desc = std::move(next);
    s.applied = std::move(applied);
    if (cut) s.cut = true;
    stream.applyTo(s.stream);
    // A new frame for a new desc, or for a newer seq (its frame echoes it). Stream settings alone
    // change no picture: fps is kept by nextDue, a refinement by refinedVersion.
    const bool newSeq = seq && *seq > s.inputSeq;
    if (seq) s.inputSeq = std::max(s.inputSeq, *seq);
    if (descPatch && !s.inputAt) s.inputAt = Clock::now();
    if (newSeq) {
        // The frame that echoes this seq carries its path; one without a socket read has none.
        s.path.reset();
        if (arrival) {
            s.path.emplace();
            s.path->arrived = arrival->arrived;
            (*s.path)[protocol::PathMark::Read] = arrival->read;
            (*s.path)[protocol::PathMark::Applied] = Clock::now();
        }
    }
    if (descPatch || newSeq || cut) ++s.version;
    s.lastActive = Clock::now();
    SessionInfo info = snapshot(s);
    lock.unlock();
    mCv.notify_all();
    return info;
}

bool RenderService::deleteSession(const std::string& id) {
    std::vector<std::shared_ptr<FrameSink>> ended;
    {
        std::lock_guard lock(mMutex);
        auto it = mSessions.find(id);
        if (it == mSessions.end()) return false;
        for (auto& w : it->second->sinks)
            if (auto sink = w.lock()) ended.push_back(std::move(sink));
        mDroppedHistories.push_back(it->second->applied.historyId);
        mSessions.erase(it);
    }
    for (auto& sink : ended) sink->sessionEnded();
    return true;
}

void RenderService::attach(const std::string& id, std::weak_ptr<FrameSink> sink) {
    {
        std::lock_guard lock(mMutex);
        auto it = mSessions.find(id);
        if (it == mSessions.end())
            throw ApiError(404, "unknown_session", "no session '" + id + "'");
        it->second->sinks.push_back(std::move(sink));
        // The newcomer has nothing on screen yet: make the session due, with a frame it can
        // decode on its own.
        ++it->second->version;
        if (it->second->video) it->second->video->requestKey();
        it->second->lastActive = Clock::now();
    }
    mCv.notify_all();
}

void RenderService::detach(const std::string& id, const FrameSink* sink) {
    bool ownerLeft = false;
    {
        std::lock_guard lock(mMutex);
        auto it = mSessions.find(id);
        if (it == mSessions.end()) return;
        auto& sinks = it->second->sinks;
        std::erase_if(sinks, [&](const std::weak_ptr<FrameSink>& w) {
            auto p = w.lock();
            return !p || p.get() == sink;
        });
        it->second->lastActive = Clock::now();
        ownerLeft = it->second->owner == sink;
    }
    if (ownerLeft) deleteSession(id);
}

void RenderService::requestKeyframe(const std::string& id, std::optional<std::uint64_t> seq) {
    {
        std::lock_guard lock(mMutex);
        auto it = mSessions.find(id);
        if (it == mSessions.end()) return;
        Session& s = *it->second;
        // The request is set before the session is made due, under the lock: the frame that
        // answers it cannot be rendered and coded before the request is there.
        if (s.video) s.video->requestKey();
        const bool newSeq = seq && *seq > s.inputSeq;
        if (seq) s.inputSeq = std::max(s.inputSeq, *seq);
        if (newSeq) s.path.reset();  // the frame echoes this seq, not the older input's path
        // A continuous stream sends one anyway; a session at rest renders its view again.
        if ((s.video && s.stream.fps == 0.0) || newSeq) ++s.version;
        s.lastActive = Clock::now();
    }
    mCv.notify_all();
}

void RenderService::expireIdle(Clock::time_point now) {
    // Only unwatched sessions expire, so there is no sink to tell.
    const auto idle = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(mConfig.sessionIdleS));
    for (auto it = mSessions.begin(); it != mSessions.end();) {
        Session& s = *it->second;
        const bool watched =
            std::any_of(s.sinks.begin(), s.sinks.end(), [](const auto& w) { return !w.expired(); });
        if (!watched && now - s.lastActive > idle) {
            mDroppedHistories.push_back(s.applied.historyId);
            it = mSessions.erase(it);
        } else
            ++it;
    }
}

}  // namespace bodhi::server
