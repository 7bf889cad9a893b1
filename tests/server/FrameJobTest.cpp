// FrameJob alone, with a scripted renderer: every job is answered exactly once, by encode or by
// fail with the error its client gets, whatever the renderer and the encoders do.
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "server/FrameJob.h"

namespace bodhi::server {
namespace {

using core::FrameDesc;
using core::FrameImage;

/// Renders a frame of one stage, or fails as its script says.
class ScriptedRenderer : public core::FrameRenderer {
public:
    enum class Mode { Ok, Error, Throw, AnswerThenThrow };
    Mode mode = Mode::Ok;
    FrameImage render(const FrameDesc& desc) override {
        FrameImage f;
        if (mode == Mode::Error) f.error = "out of memory";
        core::StageImage s;
        s.width = desc.width;
        s.height = desc.height;
        f.stages.push_back(s);
        return f;
    }
    void submit(const FrameDesc& desc, FrameDone done) override {
        if (mode == Mode::Throw) throw std::runtime_error("context lost");
        done(render(desc));
        if (mode == Mode::AnswerThenThrow) throw std::runtime_error("context lost after");
    }
    core::RendererInfo info() const override { return {}; }
};

struct Outcome {
    int encoded = 0, failed = 0, status = 0;
    std::string code, message;
};

FrameJob jobInto(Outcome& o) {
    FrameJob job;
    job.desc.width = 8;
    job.desc.height = 4;
    job.encode = [&o](std::shared_ptr<FrameImage> image) {
        ++o.encoded;
        EXPECT_EQ(image->stages.at(0).width, 8);
    };
    job.fail = [&o](std::shared_ptr<FrameImage>, const ApiError& e) {
        ++o.failed;
        o.status = e.status;
        o.code = e.code;
        o.message = e.what();
    };
    return job;
}

TEST(FrameJob, ARenderedFrameIsAccountedThenEncodedOnce) {
    ScriptedRenderer r;
    Outcome o;
    int accounted = 0;
    FrameJobHooks hooks;
    hooks.account = [&](const FrameDesc& d, FrameImage f) {
        ++accounted;
        EXPECT_EQ(d.width, 8);
        f.frameId = 99;
        return std::make_shared<FrameImage>(std::move(f));
    };
    FrameJob job = jobInto(o);
    job.encode = [&](std::shared_ptr<FrameImage> image) {
        ++o.encoded;
        EXPECT_EQ(image->frameId, 99u);  // the accounted frame, not the raw one
    };
    runFrameJob(r, std::move(job), hooks);
    EXPECT_EQ(accounted, 1);
    EXPECT_EQ(o.encoded, 1);
    EXPECT_EQ(o.failed, 0);
}

TEST(FrameJob, AFailedRenderIsA500WithTheRenderersError) {
    ScriptedRenderer r;
    r.mode = ScriptedRenderer::Mode::Error;
    Outcome o;
    runFrameJob(r, jobInto(o), {});
    EXPECT_EQ(o.encoded, 0);
    EXPECT_EQ(o.failed, 1);
    EXPECT_EQ(o.status, 500);
    EXPECT_EQ(o.code, "render_failed");
    EXPECT_EQ(o.message, "out of memory");
}

TEST(FrameJob, ASubmitThatThrowsFailsThisJobOnly) {
    ScriptedRenderer r;
    r.mode = ScriptedRenderer::Mode::Throw;
    Outcome o;
    EXPECT_NO_THROW(runFrameJob(r, jobInto(o), {}));
    EXPECT_EQ(o.failed, 1);
    EXPECT_EQ(o.status, 500);
    EXPECT_EQ(o.message, "context lost");
}

TEST(FrameJob, ASubmitThatThrowsAfterAnsweringIsNotAnsweredTwice) {
    ScriptedRenderer r;
    r.mode = ScriptedRenderer::Mode::AnswerThenThrow;
    Outcome o;
    runFrameJob(r, jobInto(o), {});
    EXPECT_EQ(o.encoded + o.failed, 1);
    EXPECT_EQ(o.encoded, 1);
}

TEST(FrameJob, EncodersThatRefuseTheWorkAnswer503) {
    ScriptedRenderer r;
    Outcome o;
    FrameJobHooks hooks;
    hooks.post = [](std::function<void()>) { return false; };
    runFrameJob(r, jobInto(o), hooks);
    EXPECT_EQ(o.encoded, 0);
    EXPECT_EQ(o.failed, 1);
    EXPECT_EQ(o.status, 503);
    EXPECT_EQ(o.code, "unavailable");
}

TEST(FrameJob, AFrameNotKeptIsNeitherEncodedNorFailed) {
    ScriptedRenderer r;
    Outcome o;
    FrameJob job = jobInto(o);
    int asked = 0;
    job.keep = [&](const FrameImage&) {
        ++asked;
        return false;
    };
    runFrameJobNow(r, std::move(job));  // returns: a frame not kept is answered too
    EXPECT_EQ(asked, 1);
    EXPECT_EQ(o.encoded + o.failed, 0);
}

TEST(FrameJob, PostedEncodesRunWhereThePoolRunsThem) {
    ScriptedRenderer r;
    Outcome o;
    std::function<void()> queued;
    FrameJobHooks hooks;
    hooks.post = [&](std::function<void()> f) {
        queued = std::move(f);
        return true;
    };
    runFrameJob(r, jobInto(o), hooks);
    EXPECT_EQ(o.encoded, 0);  // not inline
    ASSERT_TRUE(queued);
    queued();
    EXPECT_EQ(o.encoded, 1);
}

}  // namespace
}  // namespace bodhi::server
