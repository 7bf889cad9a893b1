#pragma once
// The seam between the server and the renderer. The server holds a FrameRenderer and calls it from
// its one render thread; tests substitute a fake. Nothing here includes GL.
#include <cstddef>
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "core/SceneLimits.h"

namespace bodhi::core {

/// One servable scene as GET /api/v1/scenes lists it.
struct SceneEntry {
    std::string name;
    std::string state;  ///< "loading" (being parsed), "ready", or "refused" (error says why)
    std::uint64_t triangles = 0;
    std::array<float, 3> boundsMin{}, boundsMax{};  ///< of every drawn instance, scene units
    std::uint64_t bytes = 0;                        ///< memory the parsed scene takes
    std::string error;
};

struct RendererInfo {
    std::string glRenderer;
    std::string glVendor;
    std::string glVersion;
    std::string device;  ///< EGL device description (index and extensions)
    int maxImageSide = kMaxImageSide;
    std::string rasterAuto;  ///< what quality.raster=auto runs on this GPU: "compute" or "hardware"
    std::vector<std::string> scenes;
    std::vector<std::string> skies;
    /// Whether the renderer can JPEG-encode the final stage itself (GPU), and if not, why.
    bool gpuJpeg = false;
    std::string gpuJpegNote;
    SceneLimits sceneLimits;  ///< what a scene file may cost (the loader refuses past it)
    /// Scene metadata, callable from any thread (empty: only `scenes` is known).
    std::function<std::vector<SceneEntry>()> sceneList;
};

/// Every method must be called from the thread that created the renderer (it owns the GL
/// context). None throws for bad per-frame input: the FrameImage's error says what was wrong.
///
/// Two ways to use it: render() returns the finished frame (the CLI, tests); submit() starts a
/// frame and returns at once, and a later poll() hands each finished frame to its callback, so
/// the caller records the next frame while the GPU still works on (and transfers) this one.
class FrameRenderer {
public:
    using FrameDone = std::function<void(FrameImage)>;
    virtual ~FrameRenderer() = default;

    /// Renders one frame and waits for it.
    virtual FrameImage render(const FrameDesc& desc) = 0;
    virtual RendererInfo info() const = 0;

    /// Starts a frame. `done` runs on this thread, inside a later poll() (or inside submit() for
    /// a frame refused at once). When maxFramesInFlight() frames are already in flight, submit()
    /// first waits for the oldest. Default: renders synchronously and calls `done` at once.
    virtual void submit(const FrameDesc& desc, FrameDone done) { done(render(desc)); }
    /// Completes every frame the GPU has finished, running their callbacks in submit order.
    /// If none is finished, first waits up to `waitMs` for the oldest. Returns how many.
    virtual std::size_t poll(double waitMs = 0.0) {
        (void)waitMs;
        return 0;
    }
    virtual std::size_t framesInFlight() const { return 0; }
    virtual std::size_t maxFramesInFlight() const { return 1; }
    /// Asks for the final stage of JPEG frames to be encoded by the renderer (StageImage::jpeg)
    /// instead of read back as RGBA8. Returns whether it will (false: no GPU encoder here, see
    /// RendererInfo::gpuJpegNote). Frames whose size or format it cannot do still come as RGBA8.
    virtual bool setGpuJpeg(bool on) {
        (void)on;
        return false;
    }
    /// Asks for the RGBA8 stages read back to be lent (StageImage::lentRgba8, read through
    /// StageImage::pixels()) instead of copied into StageImage::rgba8: completing a frame then
    /// costs the render thread no copy, and the memory stays the frame's until its last holder
    /// lets go. Returns whether it will. A renderer that has lent too much copies again.
    virtual bool setLendPixels(bool on) {
        (void)on;
        return false;
    }
    /// Frees the history FrameDesc::historyId `id` accumulates (a session closed or went
    /// idle); the next frame with that id starts a new one.
    virtual void dropHistory(std::uint64_t id) { (void)id; }
    /// GPU memory the temporal histories hold now, in bytes.
    virtual std::uint64_t historyBytes() const { return 0; }
};

}  // namespace bodhi::core
