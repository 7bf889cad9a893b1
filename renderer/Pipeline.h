#pragma once
// The frame, in the order of the stage table (docs/stages.md). Runs only the passes the asked stages need.
#include <bitset>
#include <memory>
#include <string>
#include <vector>

#include "protocol/Stage.h"
#include "renderer/FrameSetup.h"
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/passes/ComputeRaster.h"
#include "renderer/passes/GBufferPass.h"
#include "renderer/passes/LightCullPass.h"
#include "renderer/passes/ScreenPass.h"
#include "renderer/passes/ShadowMomentsPass.h"

namespace bodhi::render {

using StageSet = std::bitset<protocol::kStageCount>;

/// Adds every stage the given stages are computed from.
StageSet withDependencies(StageSet wanted);

class Pipeline {
public:
    Pipeline();
    /// Renders the stages in `wanted` (and their dependencies) into the pipeline's targets.
    /// computeRaster: the G-buffer and the shadow map through the compute rasteriser.
    void execute(const FrameSetup& setup, const SceneGpu& scene, const gl::Texture& skyCube,
                 int width, int height, int shadowMapSize, bool computePasses, bool computeRaster,
                 StageSet wanted, gl::GpuTimer& timer);
    /// Off: shadow moments are redrawn every frame (benchmarks of the seed's cost).
    void setMomentsCache(bool on) { mCacheMoments = on; }
    /// The 8-bit, top-down display view of a stage (runs the view pass unless it is `final`).
    const gl::Texture& displayView(protocol::Stage stage, bool computePasses, gl::GpuTimer& timer);
    /// The raw buffer behind a stage (depth: the D24S8 texture).
    const gl::Texture& stageBuffer(protocol::Stage stage) const;
    /// Whether the compute raster runs its one-pass 64-bit-atomic path on this GPU.
    bool rasterAtomic64() const { return mRaster.atomic64(); }
    /// Triangles the last execute()'s G-buffer drew.
    std::uint64_t trianglesDrawn() const { return mTrianglesDrawn; }
    /// Whether the last execute() reused the cached shadow moments.
    bool momentsReused() const { return mMomentsReused; }

private:
    void bindInputs(const gl::Texture& skyCube);

    /// The shadow moments depend on the scene, the light and the map size, not on the camera: a
    /// frame that changes only the camera (every orbiting client) reuses them.
    struct MomentsKey {
        std::uint64_t scene = 0;
        int size = 0;
        glm::mat4 lightViewProj{0.0f};
        bool computeRaster = false;
        std::vector<int> levels;
        bool operator==(const MomentsKey&) const = default;
    };
    MomentsKey mMomentsKey;

    gl::Buffer mFrameUbo;
    gl::Texture mNoise;
    ComputeRaster mRaster;
    GBufferPass mGBuffer;
    ShadowMomentsPass mMoments;
    LightCullPass mLightCull;
    ScreenPass mShadow, mDiffuse, mSpecular, mReflection, mComposite, mSsaoRaw, mSsao, mGrade,
        mFinal, mView;
    bool mMomentsReused = false;
    bool mCacheMoments = true;
    std::uint64_t mTrianglesDrawn = 0;
};

}  // namespace bodhi::render
