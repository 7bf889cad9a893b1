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

#include "core/AutoQualityTable.h"
#include "core/FrameRenderer.h"
#include "protocol/Stream.h"
#include "server/EncodePool.h"
#include "server/EncoderLoad.h"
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
#include "server/Session.h"
#include "server/VideoStream.h"

namespace bodhi::server {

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
    const core::RendererInfo& info() const { return mInfo; }
    bool running() const;
    std::thread::id renderThreadId() const { return mThread.get_id(); }

    /// The desc as it renders: checked against the server's limits and with quality=auto
    /// applied (FrameLimits). Throws ApiError or ValidationError.
    core::FrameDesc admit(const core::FrameDesc& desc) const;
    /// The quality=auto table (ServerConfig::autoQualityFile), loaded once at construction.
    const core::AutoQualityTable& autoQuality() const { return mAutoQuality; }

    /// Queues a stateless render of the desc's one stage (`desc` admitted already, admit());
    /// `done` runs on an encode thread (or, for a failed render, on the render thread; when the
    /// server is stopping, wherever the frame was dropped). Throws ApiError 503 when the queue
    /// is full or the server is draining. A job still queued at stop() gets a result whose
    /// error is a 503: every accepted render is answered. `clientGone`, if given, says whether
    /// the client went away: such a job is answered 499 `client_gone` instead of being
    /// rendered. Queued jobs run cheapest first by predicted cost, less the time each has
    /// waited (JobQueue.h), so a small render does not wait behind a large one and a large one
    /// waits at most about its own predicted time for cheaper ones.
    void renderOnce(core::FrameDesc desc, std::function<bool()> clientGone, RenderDone done);
    /// What `desc` (quality=auto applied) is predicted to cost on this device.
    CostPrediction predictCost(const core::FrameDesc& desc) const {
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
    /// patch. `arrival`: when the message reached the kernel and when a socket read it (its
    /// frame's InputPath starts there).
    /// `cut`: the view jumped (a cut message): the session's next frame starts a new temporal
    /// history.
    SessionInfo updateSession(const std::string& id, const nlohmann::json* descPatch,
                              const protocol::StreamSettingsPatch& stream,
                              std::optional<std::uint64_t> seq,
                              std::optional<InputArrival> arrival = {},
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
    /// Whether the session's desc, refined, is within the server's limits (admit).
    bool refinedFits(const core::FrameDesc& desc) const;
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
                                                      core::FrameDesc& desc, FramePlan& plan);
    /// What a lane's frames pass through: account() on the render thread, then the pool.
    FrameJobHooks hooks(EncodeLane lane);
    /// Takes the queued job to render next (mJobs not empty, under the lock); answers and drops
    /// the ones whose client went away. False when none is left.
    bool pickJob(Clock::time_point now, Job& out, std::unique_lock<std::mutex>& lock);
    /// Every finished frame, REST or session, passes here first (render thread): counted, and
    /// learnt by the cost model for the desc it rendered.
    std::shared_ptr<core::FrameImage> account(const core::FrameDesc& desc,
                                                  core::FrameImage image);
    void encodeAndDeliver(std::string sessionId, std::shared_ptr<core::FrameImage> image,
                          const core::Encoding& enc, const FramePlan& plan,
                          std::vector<std::shared_ptr<FrameSink>> sinks);
    /// A JPEG session's frame of `bytes` went out: its adapter moves quality and scale.
    void imageEncoded(const std::string& sessionId, std::size_t bytes, const FramePlan& plan);
    void sessionFrameDone(const std::string& sessionId);
    void expireIdle(Clock::time_point now);
    std::string newId();

    const ServerConfig& mConfig;
    RendererFactory mFactory;
    Metrics& mMetrics;
    EncodePool& mPool;
    /// Whether the encode threads are behind (sampled by the loop): video streams economise.
    EncoderLoad mEncoderLoad;
    RenderCostModel mCost;  ///< before mEncoder, which learns encode times into it
    FrameEncoder mEncoder;
    FrameJobHooks mRestHooks, mSessionHooks;
    core::RendererInfo mInfo;
    bool mGpuJpeg = false;
    const core::AutoQualityTable mAutoQuality;  ///< immutable: read from any thread

    MemoryTrim mTrim;  ///< render thread only

    mutable std::mutex mMutex;
    std::condition_variable mCv;
    SessionMap mSessions;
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
    std::unique_ptr<core::FrameRenderer> mRenderer;  ///< owned and used by mThread only
    std::thread mThread;
};

}  // namespace bodhi::server
