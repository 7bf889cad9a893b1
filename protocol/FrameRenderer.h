#pragma once
// The seam between the server and the renderer. The server holds a FrameRenderer and calls it from
// its one render thread; tests substitute a fake. Nothing here includes GL.
#include <string>
#include <vector>

#include "protocol/FrameDesc.h"
#include "protocol/FrameImage.h"

namespace bodhi::protocol {

struct RendererInfo {
    std::string glRenderer;
    std::string glVendor;
    std::string glVersion;
    std::string device;  ///< EGL device description (index and extensions)
    int maxImageSide = kMaxImageSide;
    std::string rasterAuto;  ///< what quality.raster=auto runs on this GPU: "compute" or "hardware"
    std::vector<std::string> scenes;
    std::vector<std::string> skies;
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
