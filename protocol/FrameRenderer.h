#pragma once
// The seam between the server and the renderer. The server holds a FrameRenderer and calls it from
// its one render thread; tests substitute a fake. Nothing here includes GL.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "protocol/FrameDesc.h"
#include "protocol/FrameImage.h"
#include "protocol/SceneLimits.h"

namespace bodhi::protocol {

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
    SceneLimits sceneLimits;  ///< what a scene file may cost (the loader refuses past it)
    /// Scene metadata, callable from any thread (empty: only `scenes` is known).
    std::function<std::vector<SceneEntry>()> sceneList;
};

class FrameRenderer {
public:
    virtual ~FrameRenderer() = default;
    /// Renders one frame. Must be called from the thread that created the renderer. Never throws
    /// for bad per-frame input: it returns a FrameImage whose error says what was wrong.
    virtual FrameImage render(const FrameDesc& desc) = 0;
    virtual RendererInfo info() const = 0;
};

}  // namespace bodhi::protocol
