#include "server/FrameJob.h"

#include <exception>
#include <utility>

namespace bodhi::server {

using core::FrameImage;

FrameImage failedFrame(std::exception_ptr e) {
    FrameImage failed;
    try {
        std::rethrow_exception(e);
    } catch (const std::exception& ex) {
        failed.error = ex.what();
    } catch (...) {
        failed.error = "renderer threw";
    }
    return failed;
}

void runFrameJob(core::FrameRenderer& renderer, FrameJob job, const FrameJobHooks& hooks) {
    auto shared = std::make_shared<FrameJob>(std::move(job));
    // The renderer calls this once; `fired` keeps a submit() that throws after taking the frame
    // from answering it twice.
    auto fired = std::make_shared<bool>(false);
    auto onFrame = [job = shared, fired, hooks](FrameImage frame) {
        if (std::exchange(*fired, true)) return;
        auto image = hooks.account ? hooks.account(job->desc, std::move(frame))
                                   : std::make_shared<FrameImage>(std::move(frame));
        if (job->keep && !job->keep(*image)) return;
        if (!image->ok()) {
            job->fail(image, ApiError(500, "render_failed", image->error.substr(0, 512)));
            return;
        }
        // Encoding runs on the pool: the render thread goes straight back to the GPU.
        auto encode = [job, image] { job->encode(image); };
        if (!hooks.post)
            encode();
        else if (!hooks.post(encode))
            job->fail(image, ApiError(503, "unavailable", "server stopping", {}, 1));
    };
    try {
        renderer.submit(shared->desc, onFrame);
    } catch (...) {
        // submit() reports in FrameImage.error; a throw (a lost context) must still fail only
        // this frame, and leave the render thread serving the others.
        onFrame(failedFrame(std::current_exception()));
    }
}

void runFrameJobNow(core::FrameRenderer& renderer, FrameJob job) {
    auto answered = std::make_shared<bool>(false);
    auto encode = std::move(job.encode);
    auto fail = std::move(job.fail);
    job.encode = [answered, encode](std::shared_ptr<FrameImage> image) {
        *answered = true;
        encode(std::move(image));
    };
    job.fail = [answered, fail](std::shared_ptr<FrameImage> image, const ApiError& e) {
        *answered = true;
        fail(std::move(image), e);
    };
    if (job.keep) {
        auto keep = std::move(job.keep);
        job.keep = [answered, keep](const FrameImage& image) {
            const bool kept = keep(image);
            if (!kept) *answered = true;
            return kept;
        };
    }
    runFrameJob(renderer, std::move(job), {});
    while (!*answered) renderer.poll(1000.0);
}

}  // namespace bodhi::server
