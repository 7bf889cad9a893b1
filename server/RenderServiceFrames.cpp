// RenderService's frame path: a REST job or a session's next frame as one FrameJob (submitted on
// the render thread), accounted when it comes back, encoded on the pool and delivered.
#include <algorithm>
#include <cmath>

#include "protocol/Json.h"
#include "protocol/Stream.h"
#include "server/Http.h"
#include "server/RenderService.h"

namespace bodhi::server {

using core::FrameDesc;
using core::FrameImage;

namespace {

// The frame rate that rate control plans for in a session without one (fps 0: a frame whenever
// the view changes, which while a user drags is about the input rate).
constexpr double kPlannedFps = 30.0;

/// A session frame's failure as a WebSocket text: with the input seq that frame would have
/// echoed, as validation errors carry the seq of their message.
std::string errorText(const ApiError& e, std::uint64_t seq) {
    nlohmann::json j = nlohmann::json::parse(errorJson(e));
    j["type"] = "error";
    j["seq"] = seq;
    return j.dump();
}

}  // namespace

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
    return {
        [this](const FrameDesc& desc, FrameImage frame) { return account(desc, std::move(frame)); },
        [this, lane](std::function<void()> encode) { return mPool.post(lane, std::move(encode)); }};
}

void RenderService::submitJob(Job job) {
    const core::Encoding enc = core::encodingOf(job.desc);  // quality=auto already applied
    const core::Stage stage =
        job.desc.stages.empty() ? core::Stage::Final : job.desc.stages.front();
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
            const core::StageImage* st = nullptr;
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
    job.encode = [this, id, plan, enc = core::encodingOf(job.desc),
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
                                                                 FrameDesc& desc, FramePlan& plan) {
    const auto now = Clock::now();
    if (s.stream.fps > 0.0) {
        const auto period = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / s.stream.fps));
        // Keep the cadence, but never try to catch up on frames that were skipped.
        s.nextDue = std::max(s.nextDue + period, now);
    }
    desc = s.applied;
    if (refined) protocol::refine(desc);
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
    const bool video = core::isVideo(desc.format);
    const double askedBps =
        video ? 1000.0 * protocol::askedBitrateKbps(s.stream, desc.width, desc.height) : 0.0;
    if (s.stream.adapt) s.adapt.update(now, links, askedBps);
    if (video) {
        if (!s.video) s.video = std::make_shared<VideoStream>(mConfig.video, &mEncoderLoad);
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
                                     std::shared_ptr<core::FrameImage> image,
                                     const core::Encoding& enc, const FramePlan& plan,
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
                if (st.stage == core::Stage::Final)
                    unit = plan.video->encode(st, image->frameId, plan.fps, plan.bitrateKbps);
            if (unit && unit->switched) ++mMetrics.videoEconomySwitches;
            // Overtaken by a newer frame already coded: this one is not sent at all.
            dropped = !unit &&
                      std::any_of(image->stages.begin(), image->stages.end(), [](const auto& st) {
                          return st.stage == core::Stage::Final;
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

}  // namespace bodhi::server
