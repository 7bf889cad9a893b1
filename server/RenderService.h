#pragma once
// The one render thread and the sessions it serves. Latest wins: a session holds only its newest
// FrameDesc and is rendered when that changed (or at its target fps), and only while one of its
// sockets has room in its one-frame mailbox, so a slow client costs no GPU time and queues nothing.
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "protocol/AutoQualityTable.h"
#include "protocol/FrameRenderer.h"
#include "protocol/Stream.h"
#include "server/EncodePool.h"
#include "server/FrameEncoder.h"
#include "server/FrameJob.h"
#include "server/FrameLimits.h"
#include "server/JobQueue.h"
#include "server/LinkAdapter.h"
#include "server/MemoryTrim.h"
#include "server/Metrics.h"
#include "server/RenderCost.h"
#include "server/Serve.h"
#include "server/ServerConfig.h"
#include "server/VideoStream.h"

namespace bodhi::server {

/// The way of the input a frame echoes: when it was read off its socket, and when its frame
/// reached each protocol::PathMark up to Encoded (the socket stamps the rest). Spans between
/// marks go to /metrics and into the frame header (protocol/Stream.h).
struct InputPath {
    std::chrono::steady_clock::time_point read;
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
    std::vector<protocol::ImageFormat> formats;  ///< of each message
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
    int jpegQuality = 0;  ///< the JPEG quality sent (0: as asked)
    double scale = 1.0;   ///< of the asked size (JPEG)
    std::string videoEncoder;  ///< empty unless the session has streamed video
    std::uint64_t videoUnits = 0, videoKeys = 0;
};

struct SessionInfo {
    std::string id;
    protocol::FrameDesc desc;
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

class RenderService {
public:
    using RenderDone = std::function<void(RenderResult)>;

    RenderService(const ServerConfig& config, RendererFactory factory, Metrics& metrics,
                  EncodePool& pool);
    ~RenderService();
    RenderService(const RenderService&) = delete;
    RenderService& operator=(const RenderService&) = delete;

    /// Starts the render thread, which calls the factory; rethrows what the factory threw.
    void start();
    void stop();
    const protocol::RendererInfo& info() const { return mInfo; }
    bool running() const;
    std::thread::id renderThreadId() const { return mThread.get_id(); }

    /// The desc as it renders: checked against the server's limits and with quality=auto
    /// applied (FrameLimits). Throws ApiError or ValidationError.
    protocol::FrameDesc admit(const protocol::FrameDesc& desc) const;
    /// The quality=auto table (ServerConfig::autoQualityFile), loaded once at construction.
    const protocol::AutoQualityTable& autoQuality() const { return mAutoQuality; }

    /// Queues a stateless render of the desc's one stage; `done` runs on an encode thread (or,
    /// for a failed render, on the render thread; when the server is stopping, wherever the
    /// frame was dropped). Throws ApiError 503 when
    /// the queue is full or the server is draining. A job still queued at stop() gets a result
    /// whose error is a 503: every accepted render is answered. `clientGone`, if given, says
    /// whether the client went away: such a job is answered 499 `client_gone` instead of being
    /// rendered. Queued jobs run cheapest first by predicted cost, less the time each has
    /// waited (RenderService.cpp, pickJob), so a small render does not wait behind a large one
    /// and a large one waits at most about its own predicted time for cheaper ones.
    /// `desc` is admitted already (admit()).
    void renderOnce(protocol::FrameDesc desc, std::function<bool()> clientGone, RenderDone done);
    /// What `desc` (quality=auto applied) is predicted to cost on this device.
    CostPrediction predictCost(const protocol::FrameDesc& desc) const {
        return mCost.predict(desc);
    }
    /// Whether JPEG frames' final stage is encoded by the renderer's GPU encoder.
    bool gpuJpeg() const { return mGpuJpeg; }

    /// SIGTERM: new renders and sessions get 503 from now on; queued work carries on.
    void beginDrain();
    bool draining() const;
    /// No stateless render queued or running.
    bool jobsIdle() const;

    /// `descPatch` may be null (defaults). Throws ApiError 503 over the session limit (of all,
    /// or, with tokens configured, of `ownerId`'s).
    SessionInfo createSession(const nlohmann::json* descPatch, protocol::StreamSettings stream,
                              const FrameSink* owner = nullptr, const std::string& ownerId = {});
    std::optional<SessionInfo> session(const std::string& id) const;
    std::vector<SessionInfo> sessions() const;
    std::size_t sessionCount() const;
    /// Latest wins: applies the patch (all or nothing), the stream settings it names and the
    /// input sequence. Throws ApiError 404 for an unknown id, ValidationError/ApiError for a bad
    /// patch. `readAt`: when a socket read the message (its frame's InputPath starts there).
    /// `cut`: the view jumped (a cut message): the session's next frame starts a new temporal
    /// history.
    SessionInfo updateSession(const std::string& id, const nlohmann::json* descPatch,
                              const protocol::StreamSettingsPatch& stream,
                              std::optional<std::uint64_t> seq,
                              std::optional<std::chrono::steady_clock::time_point> readAt = {},
                              bool cut = false);
    bool deleteSession(const std::string& id);
    /// Throws ApiError 404 for an unknown id. A new watcher gets a frame at once.
    void attach(const std::string& id, std::weak_ptr<FrameSink> sink);
    /// A socket-created session ends when its creating socket leaves.
    void detach(const std::string& id, const FrameSink* sink);
    /// A sink's mailbox emptied: a session waiting for room may render now.
    void wake();
    /// The session's next video frame is an IDR (no-op for unknown ids and image sessions), and
    /// it is rendered again: `seq`, if given, is the input its frame echoes (a keyframe message's).
    void requestKeyframe(const std::string& id, std::optional<std::uint64_t> seq = std::nullopt);

private:
    using Clock = std::chrono::steady_clock;
    struct Session {
        std::string id;
        protocol::FrameDesc desc;     ///< as asked (a GET shows "quality": "auto")
        protocol::FrameDesc applied;  ///< as it renders: admit() of desc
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
        /// Its temporal history in the renderer (FrameDesc::historyId), and whether the next
        /// frame drops it (a cut).
        std::uint64_t historyId = 0;
        bool cut = false;
        /// Created with the session's first video frame; kept across format changes.
        std::shared_ptr<VideoStream> video;
        RateAdapter adapt;
        /// Counts switches between video and images: each starts link adaptation afresh (a
        /// bitrate is no JPEG budget), and frames rendered before one do not steer the new one.
        std::uint64_t adaptEpoch = 0;
    };
    /// What an encode job needs of its session, taken under the lock when the frame is recorded.
    struct FramePlan {
        std::uint64_t inputSeq = 0;
        std::optional<Clock::time_point> inputAt;
        std::optional<InputPath> path;       ///< marked up to Submitted on the render thread
        std::shared_ptr<VideoStream> video;  ///< set for video frames
        int bitrateKbps = 0;
        double fps = 30.0;
        int askedJpegQuality = 0;  ///< before adaptation, after quality=auto
        bool adapt = false;
        std::uint64_t adaptEpoch = 0;
    };
    using Job = RenderJob;

    /// Histories of deleted or expired sessions, freed by the render thread (which alone may
    /// call the renderer).
    std::vector<std::uint64_t> mDroppedHistories;
    std::uint64_t mNextHistoryId = 1;
    void loop();
    /// The next session to render, round robin, and whether its frame is a still refinement.
    std::shared_ptr<Session> pickDueSession(Clock::time_point now, Clock::time_point& wake,
                                            bool& refined);
    /// Whether the session's desc, refined, is within the server's limits (admit).
    bool refinedFits(const protocol::FrameDesc& desc) const;
    /// A session frame was rendered (`costMs`: its GPU or render-thread time, the larger): notes
    /// the cost of a normal frame, and says whether a still refinement of `version` is still
    /// worth sending (false, counted as dropped, when newer input came or the session is gone).
    bool keepFrame(const std::string& id, bool refined, std::uint64_t version, double costMs);
    /// Both submit one FrameJob (server/FrameJob.h), on the render thread.
    void renderSession(const std::shared_ptr<Session>& s, bool refined,
                       std::unique_lock<std::mutex>& lock);
    void submitJob(Job job);
    /// Takes what the session's next frame needs under the lock: the desc it renders (refined,
    /// adapted to its link), its plan, and the sinks to deliver to.
    std::vector<std::shared_ptr<FrameSink>> planFrame(Session& s, bool refined,
                                                      protocol::FrameDesc& desc, FramePlan& plan);
    /// What a lane's frames pass through: account() on the render thread, then the pool.
    FrameJobHooks hooks(EncodeLane lane);
    /// Takes the queued job to render next (mJobs not empty, under the lock); answers and drops
    /// the ones whose client went away. False when none is left.
    bool pickJob(Clock::time_point now, Job& out, std::unique_lock<std::mutex>& lock);
    /// Every finished frame, REST or session, passes here first (render thread): counted, and
    /// learnt by the cost model for the desc it rendered.
    std::shared_ptr<protocol::FrameImage> account(const protocol::FrameDesc& desc,
                                                  protocol::FrameImage image);
    void encodeAndDeliver(std::string sessionId, std::shared_ptr<protocol::FrameImage> image,
                          const protocol::Encoding& enc, const FramePlan& plan,
                          std::vector<std::shared_ptr<FrameSink>> sinks);
    /// A JPEG session's frame of `bytes` went out: its adapter moves quality and scale.
    void imageEncoded(const std::string& sessionId, std::size_t bytes, const FramePlan& plan);
    void sessionFrameDone(const std::string& sessionId);
    void expireIdle(Clock::time_point now);
    SessionInfo snapshot(const Session& s) const;
    std::string newId();

    const ServerConfig& mConfig;
    RendererFactory mFactory;
    Metrics& mMetrics;
    EncodePool& mPool;
    RenderCostModel mCost;  ///< before mEncoder, which learns encode times into it
    FrameEncoder mEncoder;
    FrameJobHooks mRestHooks, mSessionHooks;
    protocol::RendererInfo mInfo;
    bool mGpuJpeg = false;
    const protocol::AutoQualityTable mAutoQuality;  ///< immutable: read from any thread

    MemoryTrim mTrim;  ///< render thread only

    mutable std::mutex mMutex;
    std::condition_variable mCv;
    std::map<std::string, std::shared_ptr<Session>> mSessions;
    JobQueue mJobs;
    std::string mLastSession;  ///< round-robin cursor
    bool mPreferJob = false;
    int mJobsInFlight = 0;  ///< stateless renders submitted and not yet answered
    bool mDraining = false;
    bool mStop = false;
    bool mRunning = false;
    std::uint64_t mNextFrameId = 1;
    std::uint64_t mIdCounter = 0;
    std::uint64_t mIdSalt = 0;
    std::unique_ptr<protocol::FrameRenderer> mRenderer;  ///< owned and used by mThread only
    std::thread mThread;
};

}  // namespace bodhi::server
