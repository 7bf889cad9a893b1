#pragma once
// The GL renderer behind core::FrameRenderer: owns the EGL context, the loaded scenes and
// skies, and the pipeline. Construct, use and destroy it on one thread (the render thread).
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "core/FrameRenderer.h"

namespace bodhi::render {

struct RendererOptions {
    int gpuIndex = -1;      ///< EGL device index; -1: first hardware device, else software
    std::string scenePath;  ///< glTF served as scene "default"; empty: the built default scene
    std::string assetDir;   ///< empty: resolveAssetDir's order
    /// The data folder a command chose (serve's --data-dir; core::dataDir resolves it, "" =
    /// none chosen): its assets/ is where the scene and skies are unless assetDir or
    /// $BODHI_ASSETS says otherwise.
    std::string dataDir;
    std::string defaultSky = "forest";
    bool log = true;  ///< print GL/EGL information at start
    /// Anisotropic filtering limit of material textures (1 = off). Tests comparing raster paths
    /// on llvmpipe set 1: its anisotropic sampler differs between fragment and compute shaders.
    float maxAnisotropy = 8.0f;
    /// Build the GPU JPEG encoder (setGpuJpeg still decides per renderer whether it is used).
    /// A shader that fails to compile only disables it: frames then come back as RGBA8.
    bool gpuJpeg = true;
    core::SceneLimits sceneLimits;  ///< what each scene file may cost
    std::string scenesDir;              ///< every .gltf/.glb here is served by its file stem
    /// Memory for parsed scenes waiting to be uploaded, and for scenes on the GPU (each).
    std::uint64_t sceneCacheBytes = 2ull << 30;
    /// Render one small frame of the default scene at start (shaders compiled, the scene's
    /// sky-visibility maps and the default light's shadow map drawn), so that the first frame a
    /// client asks for does not pay for them. `bodhi serve` turns it on.
    bool warmUp = false;
};

/// Frames a Renderer keeps in flight (each with its own readback buffers and fence).
inline constexpr std::size_t kFramesInFlight = 3;
/// With setLendPixels on: at most this many completed frames hold lent readback memory, and at
/// most kMaxLentBytes of it; a frame completed beyond either is copied out as without lending.
inline constexpr std::size_t kMaxLentFrames = 8;
inline constexpr std::size_t kMaxLentBytes = std::size_t(768) << 20;

/// Where the default scene and skies are: `fromOptions`, then $BODHI_ASSETS, then `dataDir`/assets
/// for a data folder (core::dataDir), then the build's folder.
std::string resolveAssetDir(const std::string& fromOptions, std::string_view dataDir);

class Renderer final : public core::FrameRenderer {
public:
    explicit Renderer(const RendererOptions& options);
    ~Renderer() override;
    core::FrameImage render(const core::FrameDesc& desc) override;
    core::RendererInfo info() const override;
    void submit(const core::FrameDesc& desc, FrameDone done) override;
    std::size_t poll(double waitMs = 0.0) override;
    std::size_t framesInFlight() const override;
    std::size_t maxFramesInFlight() const override;
    bool setGpuJpeg(bool on) override;
    bool setLendPixels(bool on) override;
    void dropHistory(std::uint64_t id) override;
    std::uint64_t historyBytes() const override;
    /// Histories kept at most (the least recently used goes first), and how long an unused one
    /// is kept.
    static constexpr std::size_t kMaxHistories = 256;
    static constexpr double kHistoryIdleSeconds = 30.0;
    /// Frames whose readback memory is lent to a FrameImage still alive (tests).
    std::size_t framesLent() const;
    /// Makes a glTF file available as FrameDesc::scene `name` (parsed now on a worker thread,
    /// uploaded on first use).
    void registerScene(const std::string& name, const std::string& path);
    /// Makes an EXR lat-long file available as FrameDesc::sky `name` (loaded on first use).
    void registerSky(const std::string& name, const std::string& path);
    /// The camera a desc without one gets for `scene` (loads the scene; throws SceneError).
    core::Camera framingCamera(const std::string& scene);
    /// Whether shadow moments are reused while scene, light and map size hold (default on);
    /// off, every frame pays for them, as the seed did (benchmarks).
    void setShadowCache(bool on);

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace bodhi::render
