#pragma once
// The GL renderer behind protocol::FrameRenderer: owns the EGL context, the loaded scenes and
// skies, and the pipeline. Construct, use and destroy it on one thread (the render thread).
#include <map>
#include <memory>
#include <string>

#include "protocol/FrameRenderer.h"

namespace bodhi::render {

struct RendererOptions {
    int gpuIndex = -1;         ///< EGL device index; -1: first hardware device, else software
    std::string scenePath;     ///< glTF served as scene "default"; empty: the built default scene
    std::string assetDir;      ///< empty: $BODHI_ASSETS, else the build's asset folder
    std::string defaultSky = "forest";
    bool log = true;           ///< print GL/EGL information at start
};

/// Where the default scene and skies are: options, then $BODHI_ASSETS, then the build's folder.
std::string resolveAssetDir(const std::string& fromOptions);

class Renderer final : public protocol::FrameRenderer {
public:
    explicit Renderer(const RendererOptions& options);
    ~Renderer() override;
    protocol::FrameImage render(const protocol::FrameDesc& desc) override;
    protocol::RendererInfo info() const override;
    /// Makes a glTF file available as FrameDesc::scene `name` (loaded on first use).
    void registerScene(const std::string& name, const std::string& path);
    /// Makes an EXR lat-long file available as FrameDesc::sky `name` (loaded on first use).
    void registerSky(const std::string& name, const std::string& path);

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace bodhi::render
