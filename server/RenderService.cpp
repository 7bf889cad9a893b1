#include "server/RenderService.h"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <random>
#include <stdexcept>
#include <utility>

#include "protocol/Json.h"
#include "protocol/Stream.h"
#include "server/Http.h"

namespace bodhi::server {

using protocol::FrameDesc;
using protocol::FrameImage;

namespace {

// Frames of one session in flight at once (on the GPU or encoding); more would only queue.
constexpr int kMaxEncodesPerSession = 2;
// The frame rate that rate control plans for in a session without one (fps 0: a frame whenever
// the view changes, which while a user drags is about the input rate).
constexpr double kPlannedFps = 30.0;
// A still refinement renders 2x2 supersampled: about three to four frames' work on a CPU
// renderer. It waits for a rest of at least this many of the session's last frame times.
constexpr double kRefineRestPerFrameCost = 2.0;

/// A session frame's failure as a WebSocket text: with the input seq that frame would have
/// echoed, as validation errors carry the seq of their message.
std::string errorText(const ApiError& e, std::uint64_t seq) {
    nlohmann::json j = nlohmann::json::parse(errorJson(e));
    j["type"] = "error";
    j["seq"] = seq;
    return j.dump();
}

}  // namespace

nlohmann::json toJson(const SessionInfo& s) {
    return {{"id", s.id},
            {"desc", protocol::toJson(s.desc)},
            {"fps", s.stream.fps},
            {"refine_ms", s.stream.refineMs},
            {"bitrate_kbps",
             protocol::askedBitrateKbps(s.stream, s.desc.width, s.desc.height)},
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

RenderService::RenderService(const ServerConfig& config, RendererFactory factory, Metrics& metrics,
                             EncodePool& pool)
    : mConfig(config),
      mFactory(std::move(factory)),
      mMetrics(metrics),
      mPool(pool),
      mEncoder(&metrics, &mCost),
      mRestHooks(hooks(EncodeLane::Rest)),
      mSessionHooks(hooks(EncodeLane::Session)),
      mAutoQuality(protocol::AutoQualityTable::load(config.autoQualityFile.empty()
                                                        ? protocol::defaultAutoQualityPath()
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
    answerAll(dropped, std::make_exception_ptr(ApiError(
                           503, "shutting_down", "the server stopped before rendering this", {}, 5)));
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

void RenderService::renderOnce(FrameDesc desc, std::function<bool()> clientGone,
                               RenderDone done) {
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

std::string RenderService::newId() {
    // Unguessable enough that one client cannot stumble onto another's session by counting.
    std::mt19937_64 rng(mIdSalt ^ (++mIdCounter * 0x9e3779b97f4a7c15ull) ^
                        static_cast<std::uint64_t>(Clock::now().time_since_epoch().count()));
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
    return mConfig.sessionPrefix.empty() ? std::string(buf) : mConfig.sessionPrefix + "-" + buf;
}

SessionInfo RenderService::createSession(const nlohmann::json* descPatch,
                                         protocol::StreamSettings stream,
                                         const FrameSink* owner, const std::string& ownerId) {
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
    s->stream = stream;
    s->owner = owner;
    s->ownerId = ownerId;
    s->lastActive = Clock::now();
    s->historyId = mNextHistoryId++;
    mSessions[s->id] = s;
    return snapshot(*s);
}

SessionInfo RenderService::snapshot(const Session& s) const {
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
                                         std::optional<Clock::time_point> readAt, bool cut) {
    std::unique_lock lock(mMutex);
    auto it = mSessions.find(id);
    if (it == mSessions.end()) throw ApiError(404, "unknown_session", "no session '" + id + "'");
    Session& s = *it->second;
    FrameDesc next = s.desc;
    FrameDesc applied = s.applied;
    if (descPatch) {
        // Validation is pure CPU work on a small document: fine under the lock, and it keeps
        // two concurrent patches from both starting from the same old desc.
        protocol::applyPatch(next, *descPatch);
        applied = admit(next);
    }
    // A socket that watched images has no picture to predict from: video starts with an IDR.
    if (s.video && protocol::isVideo(next.format) && !protocol::isVideo(s.desc.format))
        s.video->requestKey();
    if (protocol::isVideo(next.format) != protocol::isVideo(s.desc.format)) {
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
        if (readAt) {
            s.path.emplace();
            s.path->read = *readAt;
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
        mDroppedHistories.push_back(it->second->historyId);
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

void RenderService::wake() {
    // The mailbox flag is not guarded by mMutex: taking the lock orders this notify after the
    // render thread's check-then-wait, so the wakeup cannot fall between the two and be lost.
    { std::lock_guard lock(mMutex); }
    mCv.notify_all();
}

bool RenderService::refinedFits(const FrameDesc& desc) const {
    FrameDesc r = desc;
    try {
        protocol::refine(r);
        admit(r);
        return true;
    } catch (...) {
        return false;  // e.g. twice the size over --max-size: the frame already sent stays
    }
}

bool RenderService::keepFrame(const std::string& id, bool refined, std::uint64_t version,
                              double costMs) {
    std::lock_guard lock(mMutex);
    auto it = mSessions.find(id);
    if (it == mSessions.end()) return false;  // deleted meanwhile: nobody to encode it for
    Session& s = *it->second;
    if (!refined) {
        s.frameCostMs = costMs;
        return true;
    }
    if (s.version == version) return true;
    ++s.refinementsDropped;
    ++mMetrics.refinementsDropped;
    return false;
}

std::shared_ptr<RenderService::Session> RenderService::pickDueSession(Clock::time_point now,
                                                                      Clock::time_point& wake,
                                                                      bool& refined) {
    refined = false;
    if (mSessions.empty()) return nullptr;
    // Round robin from the session after the last one rendered, so one busy session cannot
    // starve the others. A still refinement is background work: it goes only when no session
    // has a new or due frame.
    std::shared_ptr<Session> refine;
    auto start = mSessions.upper_bound(mLastSession);
    auto it = start;
    for (std::size_t n = 0; n < mSessions.size(); ++n) {
        if (it == mSessions.end()) it = mSessions.begin();
        Session& s = *it->second;
        bool room = false;
        for (const auto& w : s.sinks)
            if (auto sink = w.lock(); sink && sink->wantsFrame()) room = true;
        if (room && s.encodesInFlight < kMaxEncodesPerSession) {
            const bool changed = s.version != s.renderedVersion;
            if (changed || (s.stream.fps > 0.0 && now >= s.nextDue)) return it->second;
            if (s.stream.fps > 0.0) wake = std::min(wake, s.nextDue);
            // Still refinement: a view at rest since its frame gets that frame once more,
            // refined. Only without fps: a continuous stream would pay for it every frame.
            // Once started it cannot be taken back from the GPU, and input that comes meanwhile
            // waits for it: the rest it needs is also kRefineRestPerFrameCost times what the
            // session's last frame cost, so a pause between two moves does not start one.
            if (s.stream.fps == 0.0 && s.stream.refineMs > 0.0 && s.encodesInFlight == 0 &&
                s.refinedVersion != s.version) {
                const double restMs =
                    std::max(s.stream.refineMs, kRefineRestPerFrameCost * s.frameCostMs);
                const auto at = s.doneAt + std::chrono::duration_cast<Clock::duration>(
                                               std::chrono::duration<double, std::milli>(restMs));
                if (now < at) {
                    wake = std::min(wake, at);
                } else if (!refine) {
                    if (refinedFits(s.applied))
                        refine = it->second;
                    else
                        s.refinedVersion = s.version;
                }
            }
        }
        ++it;
    }
    refined = refine != nullptr;
    return refine;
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
        const std::size_t inFlight = mRenderer->framesInFlight();
        if (inFlight < mRenderer->maxFramesInFlight()) {
            std::shared_ptr<Session> due;
            // Alternate between stateless jobs and sessions so neither kind starves the other.
            bool refined = false;
            if (mJobs.empty() || !mPreferJob) due = pickDueSession(now, wakeAt, refined);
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
        answerAll(gone, std::make_exception_ptr(ApiError(
                            499, "client_gone", "the client closed its connection before rendering")));
        lock.lock();
        --mJobsInFlight;
    }
    if (!next) return false;
    out = std::move(*next);
    return true;
}

std::shared_ptr<FrameImage> RenderService::account(const FrameDesc& desc, FrameImage frame) {
    auto image = std::make_shared<FrameImage>(std::move(frame));
    image->frameId = mNextFrameId++;  // only the render thread touches the counter
    ++mMetrics.framesRendered;
    if (!image->ok()) ++mMetrics.renderErrors;
    mMetrics.addFrame(*image);
    mCost.observe(desc, *image);
    mTrim.frameRendered(MemoryTrim::pixelsOf(desc), Clock::now());
    return image;
}

FrameJobHooks RenderService::hooks(EncodeLane lane) {
    return {[this](const FrameDesc& desc, FrameImage frame) {
                return account(desc, std::move(frame));
            },
            [this, lane](std::function<void()> encode) {
                return mPool.post(lane, std::move(encode));
            }};
}

void RenderService::submitJob(Job job) {
    const protocol::Encoding enc = protocol::encodingOf(job.desc);  // quality=auto already applied
    const protocol::Stage stage =
        job.desc.stages.empty() ? protocol::Stage::Final : job.desc.stages.front();
    const int w = job.desc.width, h = job.desc.height;
    // Counted until answered, so a drain waits for the response and not just the render.
    {
        std::lock_guard lock(mMutex);
        ++mJobsInFlight;
    }
    auto finish = [this, done = std::make_shared<RenderDone>(std::move(job.done))](RenderResult r) {
        try {
            (*done)(std::move(r));
        } catch (...) {
            // A completion must not take down the thread it runs on; it reports its own errors.
        }
        {
            std::lock_guard lock(mMutex);
            --mJobsInFlight;
        }
        mCv.notify_all();
    };
    FrameJob frame;
    frame.desc = std::move(job.desc);
    frame.encode = [this, finish, enc, stage, w, h](std::shared_ptr<FrameImage> image) {
        RenderResult r;
        try {
            const protocol::StageImage* st = nullptr;
            for (const auto& s : image->stages)
                if (s.stage == stage) st = &s;
            if (!st || st->width != w || st->height != h)
                throw ApiError(500, "render_failed", "renderer did not produce the stage");
            try {
                r.encoded = mEncoder.encode(*st, enc, [&](auto bytes) {
                    r.bytes.assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
                });
            } catch (const std::exception& e) {
                throw ApiError(500, "encode_failed", e.what());
            }
            image->stages.clear();  // the pixels are the big part: free them now
        } catch (...) {
            r.error = std::current_exception();
        }
        r.image = std::move(image);
        finish(std::move(r));
    };
    frame.fail = [finish](std::shared_ptr<FrameImage> image, const ApiError& e) {
        RenderResult r;
        r.image = std::move(image);
        r.error = std::make_exception_ptr(e);
        finish(std::move(r));
    };
    runFrameJob(*mRenderer, std::move(frame), mRestHooks);
}

void RenderService::renderSession(const std::shared_ptr<Session>& s, bool refined,
                                  std::unique_lock<std::mutex>& lock) {
    mLastSession = s->id;
    if (refined) {
        s->refinedVersion = s->version;
        ++s->framesRefined;
        ++mMetrics.framesRefined;
    } else {
        s->renderedVersion = s->version;
    }
    FrameDesc desc;
    auto plan = std::make_shared<FramePlan>();
    std::vector<std::shared_ptr<FrameSink>> sinks = planFrame(*s, refined, desc, *plan);
    const std::string id = s->id;
    const std::uint64_t version = s->version;
    lock.unlock();

    FrameJob job;
    job.desc = std::move(desc);
    job.keep = [this, id, plan, refined, version](const FrameImage& image) {
        if (plan->path) (*plan->path)[protocol::PathMark::GpuDone] = Clock::now();
        // A still refinement is background work: once the session has newer input it shows an
        // old view, and encoding and sending it would only hold up the input's own frame.
        if (keepFrame(id, refined, version, std::max(image.gpuTotalMs, image.cpuMs))) return true;
        sessionFrameDone(id);
        return false;
    };
    job.encode = [this, id, plan, enc = protocol::encodingOf(job.desc),
                  sinks](std::shared_ptr<FrameImage> image) {
        encodeAndDeliver(id, std::move(image), enc, *plan, sinks);
    };
    job.fail = [this, id, seq = plan->inputSeq, sinks](std::shared_ptr<FrameImage>,
                                                       const ApiError& e) {
        const std::string text = errorText(e, seq);
        for (auto& sink : sinks) sink->sendText(text);
        sessionFrameDone(id);
    };
    if (plan->path) (*plan->path)[protocol::PathMark::Submitted] = Clock::now();
    runFrameJob(*mRenderer, std::move(job), mSessionHooks);
    lock.lock();
}

std::vector<std::shared_ptr<FrameSink>> RenderService::planFrame(Session& s, bool refined,
                                                                 FrameDesc& desc,
                                                                 FramePlan& plan) {
    const auto now = Clock::now();
    if (s.stream.fps > 0.0) {
        const auto period = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / s.stream.fps));
        // Keep the cadence, but never try to catch up on frames that were skipped.
        s.nextDue = std::max(s.nextDue + period, now);
    }
    desc = s.applied;
    if (refined) protocol::refine(desc);
    desc.historyId = s.historyId;
    desc.historyReset = std::exchange(s.cut, false);
    // Each session times one frame in N of its own, so every session's passes are sampled (a
    // counter over all sessions served in turn would keep landing on the same one).
    desc.timePasses = s.framesRendered % std::uint64_t(std::max(mConfig.passTimingEvery, 1)) == 0;
    plan.inputSeq = s.inputSeq;
    plan.inputAt = std::exchange(s.inputAt, std::nullopt);
    // Only the first frame that echoes an input follows its path (later ones echo it again).
    plan.path = std::exchange(s.path, std::nullopt);
    plan.fps = s.stream.fps > 0.0 ? s.stream.fps : kPlannedFps;
    plan.adapt = s.stream.adapt && !refined;
    plan.adaptEpoch = s.adaptEpoch;
    std::vector<std::shared_ptr<FrameSink>> sinks;
    std::vector<LinkReport> links;
    for (const auto& w : s.sinks)
        if (auto sink = w.lock()) {
            links.push_back(sink->link());
            sinks.push_back(std::move(sink));
        }
    const bool video = protocol::isVideo(desc.format);
    const double askedBps =
        video ? 1000.0 * protocol::askedBitrateKbps(s.stream, desc.width, desc.height) : 0.0;
    if (s.stream.adapt) s.adapt.update(now, links, askedBps);
    if (video) {
        if (!s.video) s.video = std::make_shared<VideoStream>(mConfig.video);
        plan.video = s.video;
        const double bps = plan.adapt && s.adapt.targetBps() > 0.0
                               ? std::min(askedBps, s.adapt.targetBps())
                               : askedBps;
        plan.bitrateKbps = std::max(int(protocol::kMinBitrateKbps), int(bps / 1000.0));
    }
    plan.askedJpegQuality = desc.jpegQuality;
    if (plan.adapt && !video) {
        // The link cannot carry the frames as asked: fewer JPEG bytes, then fewer pixels (the
        // client scales the picture to its view; the header says the size sent).
        desc.jpegQuality = s.adapt.jpegQuality(desc.jpegQuality);
        if (s.adapt.scale() < 1.0) {
            desc.width = std::max(16, int(std::lround(desc.width * s.adapt.scale())));
            desc.height = std::max(16, int(std::lround(desc.height * s.adapt.scale())));
        }
    }
    ++s.encodesInFlight;
    ++s.framesRendered;
    return sinks;
}

void RenderService::sessionFrameDone(const std::string& sessionId) {
    {
        std::lock_guard lock(mMutex);
        if (auto it = mSessions.find(sessionId); it != mSessions.end()) {
            --it->second->encodesInFlight;
            it->second->doneAt = Clock::now();
        }
    }
    mCv.notify_all();
}

void RenderService::encodeAndDeliver(std::string sessionId,
                                     std::shared_ptr<protocol::FrameImage> image,
                                     const protocol::Encoding& enc, const FramePlan& plan,
                                     std::vector<std::shared_ptr<FrameSink>> sinks) {
    // A video stream codes its frames one at a time, in order, and hands each to the sockets
    // before the next is coded: held from here to the delivery.
    std::unique_lock<std::mutex> streamLock;
    if (plan.video) streamLock = std::unique_lock(plan.video->lock());
    auto frame = std::make_shared<EncodedFrame>();
    frame->frameId = image->frameId;
    frame->inputSeq = plan.inputSeq;
    frame->adapt = plan.adapt;
    frame->path = plan.path;
    std::string failure;
    FrameMeta base;
    base.setFrame(*image);
    base.inputSeq = plan.inputSeq;
    base.serverTimeUs = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
            .count());
    bool dropped = false;
    try {
        std::optional<VideoStream::Unit> unit;
        if (plan.video) {
            for (const auto& st : image->stages)
                if (st.stage == protocol::Stage::Final)
                    unit = plan.video->encode(st, image->frameId, plan.fps, plan.bitrateKbps);
            // Overtaken by a newer frame already coded: this one is not sent at all.
            dropped = !unit && std::any_of(image->stages.begin(), image->stages.end(),
                                           [](const auto& st) {
                                               return st.stage == protocol::Stage::Final;
                                           });
        }
        if (!dropped) {
            frame->messages = mEncoder.messages(*image, enc, base, frame->bytes, frame->formats,
                                                unit ? &*unit : nullptr);
            frame->video = unit.has_value();
            frame->key = !unit || unit->key;
        }
    } catch (const std::exception& e) {
        failure = e.what();
    }
    if (frame->path) (*frame->path)[protocol::PathMark::Encoded] = Clock::now();
    image.reset();  // the raw pixels are the big part: free them before the sockets take over
    sessionFrameDone(sessionId);
    if (dropped) {
        // The sockets' mailboxes were not touched: let the session render again.
        wake();
        return;
    }
    if (!failure.empty()) {
        const std::string text = errorText(ApiError(500, "encode_failed", failure), plan.inputSeq);
        for (auto& sink : sinks) sink->sendText(text);
        return;
    }
    if (plan.inputAt)
        mMetrics.addInputToFrame(
            std::chrono::duration<double>(Clock::now() - *plan.inputAt).count());
    if (plan.adapt && !plan.video) imageEncoded(sessionId, frame->bytes, plan);
    for (auto& sink : sinks) sink->deliver(frame);
}

void RenderService::imageEncoded(const std::string& sessionId, std::size_t bytes,
                                 const FramePlan& plan) {
    std::lock_guard lock(mMutex);
    if (auto it = mSessions.find(sessionId);
        it != mSessions.end() && it->second->adaptEpoch == plan.adaptEpoch)
        it->second->adapt.imageEncoded(bytes, plan.fps, plan.askedJpegQuality);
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
            mDroppedHistories.push_back(s.historyId);
            it = mSessions.erase(it);
        } else
            ++it;
    }
}

}  // namespace bodhi::server
