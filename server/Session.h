#pragma once
// A session as the render thread keeps it (its desc, stream settings, versions, sinks, video
// stream and link adaptation), what it shows of itself (SessionInfo), what it streams to
// (FrameSink), and which session is rendered next (pickDueSession). Sessions are guarded by
// RenderService's lock: nothing here locks.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/FrameDesc.h"
#include "protocol/Stream.h"
#include "server/InputArrival.h"
#include "server/LinkAdapter.h"
#include "server/VideoStream.h"

namespace bodhi::server {

/// The way of the input a frame echoes: when it reached the server's kernel, and when it and
/// then its frame reached each protocol::PathMark up to Encoded (the socket stamps the rest).
/// Spans between marks go to /metrics and into the frame header (protocol/Stream.h).
struct InputPath {
    std::chrono::steady_clock::time_point arrived;
    std::array<std::chrono::steady_clock::time_point, protocol::kPathMarks> at{};
    std::chrono::steady_clock::time_point& operator[](protocol::PathMark m) {
        return at[static_cast<std::size_t>(m)];
    }
    std::chrono::steady_clock::time_point operator[](protocol::PathMark m) const {
        return at[static_cast<std::size_t>(m)];
    }
};

/// One rendered frame, encoded once and shared by every socket that watches its session: one
/// binary WebSocket message (frame header + image) per subscribed stage.
struct EncodedFrame {
    std::uint64_t frameId = 0;
    std::uint64_t inputSeq = 0;
    std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> messages;
    std::vector<core::ImageFormat> formats;  ///< of each message
    std::size_t bytes = 0;
    /// Holds a video access unit: it depends on the frames coded before it, so a socket must
    /// send every one of them in order (or skip to the next key frame), never drop one.
    bool video = false;
    bool key = true;     ///< decodable alone (images always are)
    bool adapt = false;  ///< the session adapts to its link (the socket bounds its queue by it)
    /// Set when the frame is the first to echo an input read off a socket.
    std::optional<InputPath> path;
};

/// What a session streams to (a WebSocket connection). All methods are called from the render or
/// encoder threads and must be thread-safe and non-blocking.
class FrameSink {
public:
    virtual ~FrameSink() = default;
    /// True while the sink's mailbox is empty: rendering for a full mailbox would be wasted.
    virtual bool wantsFrame() const = 0;
    virtual void deliver(std::shared_ptr<const EncodedFrame> frame) = 0;
    virtual void sendText(std::string text) = 0;
    /// The session was deleted (REST DELETE, expiry, shutdown).
    virtual void sessionEnded() = 0;
    /// What the sink last measured of its link (LinkMonitor); thread-safe.
    virtual LinkReport link() const { return {}; }
};

/// What a session's link adaptation currently sends at (stats, GET of the session).
struct AdaptInfo {
    double targetKbps = 0.0;  ///< 0: no limit (images while the link keeps up)
    bool congested = false;
    int jpegQuality = 0;       ///< the JPEG quality sent (0: as asked)
    double scale = 1.0;        ///< of the asked size (JPEG)
    std::string videoEncoder;  ///< empty unless the session has streamed video
    std::uint64_t videoUnits = 0, videoKeys = 0;
};

struct SessionInfo {
    std::string id;
    core::FrameDesc desc;
    protocol::StreamSettings stream;
    std::uint64_t inputSeq = 0;
    std::uint64_t framesRendered = 0;
    std::uint64_t framesRefined = 0;       ///< of framesRendered, still refinements
    std::uint64_t refinementsDropped = 0;  ///< of framesRefined, out of date: not sent
    std::size_t watchers = 0;
    AdaptInfo adapt;
    bool ownedBySocket = false;
    std::string ownerId;  ///< Request::owner of its creator; not in the JSON
};
nlohmann::json toJson(const SessionInfo& s);

/// One session (RenderService's lock held for every access).
struct Session {
    using Clock = std::chrono::steady_clock;
    std::string id;
    core::FrameDesc desc;     ///< as asked (a GET shows "quality": "auto")
    /// As it renders: admit() of desc, with the session's temporal history in the renderer
    /// (historyId, never 0), which quality.temporal auto and still refinement depend on.
    core::FrameDesc applied;
    protocol::StreamSettings stream;
    std::uint64_t inputSeq = 0;
    std::uint64_t version = 1;
    std::uint64_t renderedVersion = 0;
    /// Still refinement: when the session's last frame left the encoder (delivered or
    /// failed), and the version last refined (or found not to fit the limits refined). The
    /// rest is counted from delivery, so a slow frame is seen before its refinement starts.
    Clock::time_point doneAt{};
    std::uint64_t refinedVersion = 0;
    Clock::time_point nextDue{};
    /// A session its socket just created renders nothing before its client's first message or
    /// this time (kFirstMessageWaitMs), whichever comes first (RenderService::createSession).
    Clock::time_point holdUntil{};
    Clock::time_point lastActive{};
    int encodesInFlight = 0;
    std::uint64_t framesRendered = 0;
    std::uint64_t framesRefined = 0;
    std::uint64_t refinementsDropped = 0;  ///< of framesRefined, superseded before encoding
    double frameCostMs = 0.0;  ///< the last normal frame's render cost (refinement rest)
    /// When the oldest input not yet in a rendered frame arrived (input-to-frame metric).
    std::optional<Clock::time_point> inputAt;
    /// The newest input read off a socket, until a frame takes it (read and applied).
    std::optional<InputPath> path;
    std::vector<std::weak_ptr<FrameSink>> sinks;
    const FrameSink* owner = nullptr;
    std::string ownerId;
    /// Whether the next frame drops its temporal history (a cut).
    bool cut = false;
    /// Created with the session's first video frame; kept across format changes.
    std::shared_ptr<VideoStream> video;
    RateAdapter adapt;
    /// Counts switches between video and images: each starts link adaptation afresh (a
    /// bitrate is no JPEG budget), and frames rendered before one do not steer the new one.
    std::uint64_t adaptEpoch = 0;
};

using SessionMap = std::map<std::string, std::shared_ptr<Session>>;

/// What GET of the session shows (the sinks still alive counted as watchers).
SessionInfo snapshot(const Session& s);

/// Frames of one session in flight at once (on the GPU or encoding); more would only queue.
inline constexpr int kMaxEncodesPerSession = 2;
/// A still refinement renders 2x2 supersampled: about three to four frames' work on a CPU
/// renderer. It waits for a rest of at least this many of the session's last frame times.
inline constexpr double kRefineRestPerFrameCost = 2.0;
/// How long a session its socket just created waits for the client's first message before it
/// renders its default desc: a client that says what it wants right away (a size, a format) is
/// not sent a frame of the default first, which on a slow link costs seconds (1280x720 JPEG).
/// Longer than a round trip on the internet paths a user streams over.
inline constexpr double kFirstMessageWaitMs = 250.0;

struct DueSession {
    std::shared_ptr<Session> session;  ///< null: none is due
    bool refined = false;              ///< its frame is a still refinement
};
/// The next session to render, round robin from the one after `last`, so one busy session
/// cannot starve the others; only one with a sink that wants a frame and fewer than
/// `maxInFlight` frames in flight (at most kMaxEncodesPerSession). A still refinement is
/// background work: it goes only when no session has a new or due frame, and only if
/// `refinedFits(desc)` (else the session is marked refined). `wake` is moved to the soonest
/// time a session will be due.
DueSession pickDueSession(SessionMap& sessions, const std::string& last,
                          Session::Clock::time_point now, Session::Clock::time_point& wake,
                          const std::function<bool(const core::FrameDesc&)>& refinedFits,
                          int maxInFlight = kMaxEncodesPerSession);
/// Frames a session may have in flight while `encodesWaiting` encode jobs wait for one of
/// `encodeThreads` threads: kMaxEncodesPerSession while fewer wait than there are threads (the
/// next frame renders while this one encodes), one once every thread has a job waiting behind
/// the one it runs (a second frame would wait a whole encode, and its input with it: when the
/// encoders cannot keep up, latency stays one frame's render and encode, not two).
constexpr int framesInFlightAllowed(std::size_t encodesWaiting, int encodeThreads) {
    return encodesWaiting >= std::size_t(std::max(encodeThreads, 1)) ? 1 : kMaxEncodesPerSession;
}

}  // namespace bodhi::server
