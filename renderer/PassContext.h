#pragma once
// What a pass is given to record itself (PassContext), and the interface every row's pass
// implements (RecordedPass). Pipeline binds each row's reads, hands it its pooled writes, orders
// it by barriers and times it; the pass only records its own draws or dispatches.
#include <vector>

#include "core/FrameDesc.h"
#include "renderer/FrameGraph.h"
#include "renderer/FrameSetup.h"
#include "renderer/SceneGpu.h"
#include "renderer/SkyGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/gl/Readback.h"

namespace bodhi::render {

class ComputeRaster;
struct TemporalHistory;

/// Everything one frame's passes need, by name (Renderer fills it).
struct FrameContext {
    const FrameSetup& setup;
    const SceneGpu& scene;
    const SkyGpu& sky;
    const gpu::SkyOcclusionUniforms& skyOcclusion;  ///< skyOcclusionUniforms(), FrameSetup.h
    const core::Quality& quality;
    bool computeRaster = false;  ///< the G-buffer and shadow map through the compute rasteriser
    StageSet wanted;
    gl::GpuTimer& timer;
    /// The history a temporal frame resolves against and into (null: quality.temporal off).
    TemporalHistory* history = nullptr;
    /// Drop the history first (FrameDesc::historyReset).
    bool historyReset = false;
    /// What the frame's lighting is (the sun, the point lights, the exposure, the sky): a
    /// history made under other lighting is clipped harder.
    std::string lighting;
    /// What the frame must share with the history's to use it (scene, sky, render scale).
    std::string historyKey;
};

/// What an output row (the view, the encoders) is asked to do for one stage read back.
struct OutputRequest {
    core::Stage stage = core::Stage::Final;
    const gl::Texture* source = nullptr;      ///< the encoders: the 8-bit view they encode
    const gl::ReadbackBuffer* out = nullptr;  ///< the encoders: where the stream goes
    int jpegQuality = core::kDefaultJpegQuality;
    core::JpegChroma jpegChroma = core::JpegChroma::Sub420;
};

/// A pooled target: a texture the pipeline allocated from its resource row, with a framebuffer
/// for passes that draw it.
struct PooledTarget {
    gl::Texture texture{};
    gl::Framebuffer fbo{};
};

/// One frame as its passes see it.
struct PassContext {
    const FrameContext& frame;
    FrameFacts facts;
    int width = 0, height = 0;              ///< Extent::Render
    int outputWidth = 0, outputHeight = 0;  ///< Extent::Output
    /// Level of detail per mesh for the camera and for the shadow map (SceneGpu::lodLevels).
    const std::vector<int>& cameraLevels;
    const std::vector<int>& lightLevels;
    ComputeRaster& raster;
    /// The row's pooled write (its one target), or null for rows that allocate their own.
    const PooledTarget* target = nullptr;
    const OutputRequest* request = nullptr;  ///< output rows only
};

/// The pass behind a row of kPasses.
class RecordedPass {
public:
    virtual ~RecordedPass() = default;
    /// Sizes the targets the pass allocates itself (Storage::Pass) for this frame.
    virtual void resize(const PassContext&) {}
    /// Rows marked reusable: whether its writes of an earlier frame hold for this one.
    virtual bool current(const PassContext&) const { return false; }
    /// Records the pass. Its reads are bound at their units, its pooled write is ctx.target.
    virtual void record(const PassContext& ctx) = 0;
    /// After record() returned: a reusable pass remembers what its writes depend on (a frame
    /// that failed mid-pass leaves the next one to redraw).
    virtual void recorded(const PassContext&) {}
    /// A target it allocates (Storage::Pass), or null.
    virtual const gl::Texture* target(Resource) const { return nullptr; }
    /// Binds a buffer resource it allocates (Format::Buffer) for a pass that reads it.
    virtual void bindBuffers(Resource) const {}
};

}  // namespace bodhi::render
