#pragma once
// One frame from its desc to its encoded bytes: the one path of every frame the server renders
// (REST renders and session frames) and of the CLI's `render` and `bench`. The job is submitted
// to the renderer and answered exactly once, a submit() that throws included; the frame that
// comes back is accounted, may be dropped (keep), and is handed to an encode thread (or encoded
// inline), which turns it into bytes. A failed render or an encoder that refuses the work ends
// in `fail` with the error the client gets.
#include <functional>
#include <memory>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "core/FrameRenderer.h"
#include "server/Http.h"

namespace bodhi::server {

struct FrameJob {
    core::FrameDesc desc;
    /// Render thread, once the frame is back and accounted: false ends the job here (the frame
    /// is no longer wanted; keep has done whatever that needs). Null: every frame is kept.
    std::function<bool(const core::FrameImage&)> keep;
    /// The encode thread (or inline): turns the rendered frame into bytes and answers.
    std::function<void(std::shared_ptr<core::FrameImage>)> encode;
    /// The frame cannot be encoded: 500 render_failed (its error), or 503 unavailable when the
    /// encoders are stopping. `image` is the frame as it came back (its timings).
    std::function<void(std::shared_ptr<core::FrameImage>, const ApiError&)> fail;
};

/// Where a runner's frames go besides the job.
struct FrameJobHooks {
    /// Render thread: every finished frame passes here first (counted, given its id, learnt by
    /// the cost model). Null: taken as it is.
    std::function<std::shared_ptr<core::FrameImage>(const core::FrameDesc&,
                                                        core::FrameImage)>
        account;
    /// Hands an encode to an encode thread; false when it will not run it (stopping). Null:
    /// the encode runs inline, on the render thread.
    std::function<bool(std::function<void()>)> post;
};

/// Submits `job` to `renderer` (on the renderer's thread); it completes inside a later poll().
void runFrameJob(core::FrameRenderer& renderer, FrameJob job, const FrameJobHooks& hooks);

/// Runs `job` to its end on this thread (submit, then poll until it is answered), its encode
/// inline, for a caller that owns the renderer and has nothing else in flight (the CLI).
void runFrameJobNow(core::FrameRenderer& renderer, FrameJob job);

/// What a renderer that threw instead of reporting in FrameImage.error is answered with.
core::FrameImage failedFrame(std::exception_ptr e);

}  // namespace bodhi::server
