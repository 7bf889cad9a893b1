#include "server/Session.h"

#include <algorithm>

#include "codec/Video.h"
#include "protocol/Json.h"

namespace bodhi::server {

namespace {

using Clock = Session::Clock;

bool hasRoom(const Session& s, int maxInFlight) {
    if (s.encodesInFlight >= std::min(maxInFlight, kMaxEncodesPerSession)) return false;
    for (const auto& w : s.sinks)
        if (auto sink = w.lock(); sink && sink->wantsFrame()) return true;
    return false;
}

/// Still refinement: a view at rest since its frame gets that frame once more, refined. Only
/// without fps: a continuous stream would pay for it every frame. Once started it cannot be
/// taken back from the GPU, and input that comes meanwhile waits for it: the rest it needs is
/// also kRefineRestPerFrameCost times what the session's last frame cost, so a pause between
/// two moves does not start one. True when the rest is over (else `wake` is moved to its end).
bool refinementDue(const Session& s, Clock::time_point now, Clock::time_point& wake) {
    if (s.stream.fps != 0.0 || s.stream.refineMs <= 0.0 || s.encodesInFlight != 0 ||
        s.refinedVersion == s.version)
        return false;
    const double restMs = std::max(s.stream.refineMs, kRefineRestPerFrameCost * s.frameCostMs);
    const auto at = s.doneAt + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double, std::milli>(restMs));
    if (now >= at) return true;
    wake = std::min(wake, at);
    return false;
}

}  // namespace

nlohmann::json toJson(const SessionInfo& s) {
    return {{"id", s.id},
            {"desc", protocol::toJson(s.desc)},
            {"fps", s.stream.fps},
            {"refine_ms", s.stream.refineMs},
            {"bitrate_kbps", protocol::askedBitrateKbps(s.stream, s.desc.width, s.desc.height)},
            {"adapt", s.stream.adapt},
            {"link",
             {{"target_kbps", s.adapt.targetKbps},
              {"congested", s.adapt.congested},
              {"jpeg_quality", s.adapt.jpegQuality},
              {"scale", s.adapt.scale},
              {"video_encoder", s.adapt.videoEncoder},
              {"video_units", s.adapt.videoUnits},
              {"video_keys", s.adapt.videoKeys}}},
            {"input_seq", s.inputSeq},
            {"frames_rendered", s.framesRendered},
            {"frames_refined", s.framesRefined},
            {"refinements_dropped", s.refinementsDropped},
            {"watchers", s.watchers},
            {"owned_by_socket", s.ownedBySocket}};
}

SessionInfo snapshot(const Session& s) {
    SessionInfo i;
    i.id = s.id;
    i.desc = s.desc;
    i.stream = s.stream;
    i.inputSeq = s.inputSeq;
    i.framesRendered = s.framesRendered;
    i.framesRefined = s.framesRefined;
    i.refinementsDropped = s.refinementsDropped;
    for (const auto& w : s.sinks) i.watchers += w.expired() ? 0 : 1;
    i.adapt.targetKbps = s.adapt.targetBps() / 1000.0;
    i.adapt.congested = s.adapt.congested();
    i.adapt.jpegQuality = s.adapt.jpegQuality(s.desc.jpegQuality);
    i.adapt.scale = s.adapt.scale();
    if (s.video) {
        i.adapt.videoEncoder = codec::video::encoderChoice().name;
        i.adapt.videoUnits = s.video->units();
        i.adapt.videoKeys = s.video->keys();
    }
    i.ownedBySocket = s.owner != nullptr;
    i.ownerId = s.ownerId;
    return i;
}

DueSession pickDueSession(SessionMap& sessions, const std::string& last, Clock::time_point now,
                          Clock::time_point& wake,
                          const std::function<bool(const core::FrameDesc&)>& refinedFits,
                          int maxInFlight) {
    std::shared_ptr<Session> refine;
    auto it = sessions.upper_bound(last);
    for (std::size_t n = 0; n < sessions.size(); ++n, ++it) {
        if (it == sessions.end()) it = sessions.begin();
        Session& s = *it->second;
        if (!hasRoom(s, maxInFlight)) continue;
        if (now < s.holdUntil) {
            wake = std::min(wake, s.holdUntil);
            continue;
        }
        const bool changed = s.version != s.renderedVersion;
        if (changed || (s.stream.fps > 0.0 && now >= s.nextDue)) return {it->second, false};
        if (s.stream.fps > 0.0) wake = std::min(wake, s.nextDue);
        if (!refinementDue(s, now, wake) || refine) continue;
        if (refinedFits(s.applied))
            refine = it->second;
        else
            s.refinedVersion = s.version;  // e.g. twice the size over --max-size: not refined
    }
    return {refine, refine != nullptr};
}

}  // namespace bodhi::server
