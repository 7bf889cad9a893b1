#pragma once
// The frame, driven by the pass table (FrameGraph.h): one pass object per row, the pooled
// targets its resource rows declare, each row's reads bound at their units, barriers where a row
// reads or overwrites what an earlier one stored, skips and reuse as the rows say, every row
// timed under its name. Nothing here knows a particular pass beyond making its object.
#include <array>
#include <memory>
#include <string>

#include "core/Stage.h"
#include "renderer/FrameGraph.h"
#include "renderer/PassContext.h"
#include "renderer/gl/Gl.h"
#include "renderer/passes/ComputeRaster.h"

namespace bodhi::render {

class Pipeline {
public:
    /// gpuJpeg: build the GPU JPEG encoder's row (a shader that fails to build leaves the row
    /// unavailable instead: frames then come back as RGBA8).
    explicit Pipeline(bool gpuJpeg = true);
    ~Pipeline();
    /// Renders the stages in `frame.wanted` (and what they are computed from).
    void execute(const FrameContext& frame);
    /// Runs an output row (view, jpeg, nv12) for one stage of the frame execute() last rendered;
    /// returns what it wrote when that is a texture (the view), else null.
    const gl::Texture* output(PassId row, const FrameContext& frame, OutputRequest request);
    /// The 8-bit, top-down display view of a stage (runs the view row unless it is `final`).
    const gl::Texture& displayView(const FrameContext& frame, core::Stage stage);
    /// The raw buffer behind a stage (depth: the pass's depth texture).
    const gl::Texture& stageBuffer(core::Stage stage) const;
    /// Whether a row's pass could be built here (output rows may be missing), and why not.
    bool available(PassId row) const { return mPasses[index(row)] != nullptr; }
    const std::string& unavailableReason(PassId row) const { return mMissing[index(row)]; }
    /// Off: a reusable row runs every frame (benchmarks of what reuse saves).
    void setReuse(PassId row, bool on) { mNoReuse.set(index(row), !on); }
    /// Whether the compute raster runs its one-pass 64-bit-atomic path on this GPU.
    bool rasterAtomic64() const { return mRaster.atomic64(); }
    /// Triangles the last execute()'s G-buffer drew.
    std::uint64_t trianglesDrawn() const { return mTrianglesDrawn; }

private:
    static constexpr std::size_t index(PassId id) { return static_cast<std::size_t>(id); }
    PassContext context(const FrameContext& frame);
    /// What a resource is on the GPU this frame (an alias is what it aliases).
    const gl::Texture& texture(Resource r, const FrameContext& frame) const;
    const void* object(Resource r, const FrameContext& frame) const;
    /// Sizes a row's pooled write for this frame (allocated on first use, kept while the size
    /// holds).
    const PooledTarget* pooledWrite(const PassInfo& row, const PassContext& ctx);
    /// Binds, orders, times and records one row.
    void run(const PassInfo& row, PassContext ctx, BarrierTracker& barriers);

    ComputeRaster mRaster;
    gl::Buffer mFrameUbo, mSkyUbo;
    gl::Texture mNoise, mEnvBrdf;
    std::array<std::unique_ptr<RecordedPass>, kPassCount> mPasses;
    std::array<std::string, kPassCount> mMissing;
    std::array<PooledTarget, kResourceCount> mPool;
    std::array<Resource, kResourceCount> mAlias{};  ///< this frame: what each resource is
    const gl::Texture* mShown = nullptr;            ///< Resource::Shown, while an output row runs
    /// What execute() derived for the frame, which its output rows share.
    FrameFacts mFacts;
    int mWidth = 0, mHeight = 0, mOutputWidth = 0, mOutputHeight = 0;
    std::vector<int> mCameraLevels, mLightLevels;
    PassSet mNoReuse;
    std::uint64_t mTrianglesDrawn = 0;
};

}  // namespace bodhi::render
