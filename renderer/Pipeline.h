#pragma once
// The frame: runs the rows of the pass table (FrameGraph.h) that the asked stages need, in order,
// binding to each pass exactly what its row says it reads.
#include <memory>
#include <string>
#include <vector>

#include "protocol/Stage.h"
#include "renderer/FrameGraph.h"
#include "renderer/FrameSetup.h"
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/passes/ComputeRaster.h"
#include "renderer/passes/GBufferPass.h"
#include "renderer/passes/LightCullPass.h"
#include "renderer/passes/ScreenPass.h"
#include "renderer/passes/ShadowMomentsPass.h"
#include "renderer/passes/SkyVisibilityPass.h"

namespace bodhi::render {

/// Everything one frame's passes need.
struct FrameContext {
    const FrameSetup& setup;
    const SceneGpu& scene;
    const gl::Texture& skyCube;
    const gl::Texture& irradianceMap;
    const gl::Texture& skyBackground;  ///< the lat-long sky (SkyGpu::background)
    const gpu::SkyOcclusionUniforms& skyOcclusion;  ///< skyOcclusionUniforms(), FrameSetup.h
    /// The size the frame renders at: the asked size x quality.supersample (the final and view
    /// passes write the asked size).
    int width = 0, height = 0, shadowMapSize = 0;
    int skyOcclusionSize = 0;   ///< quality.sky_occlusion_size
    int skyOcclusionScale = 1;  ///< quality.sky_occlusion_scale
    bool computePasses = true;   ///< screen passes as compute (else fragment) shaders
    bool computeRaster = false;  ///< the G-buffer and shadow map through the compute rasteriser
    StageSet wanted;
    gl::GpuTimer& timer;
};

class Pipeline {
public:
    Pipeline();
    /// Renders the stages in `frame.wanted` (and what they are computed from).
    void execute(const FrameContext& frame);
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
    void resize(const FrameContext& frame);
    /// Binds the resources a pass's row reads at their units.
    void bindReads(Resources reads, const FrameContext& frame);
    /// What a resource is on the GPU this frame (an alias, such as the sky occlusion at scale 1,
    /// is the object it aliases): execute() orders passes by it.
    const void* object(Resource r, const FrameContext& frame) const;
    const gl::Texture& texture(Resource r, const FrameContext& frame) const;
    /// Runs one pass (how its writes reach the next ones: passWrites in FrameGraph.h).
    void run(PassId pass, const FrameContext& frame, const std::vector<int>& cameraLevels,
             const std::vector<int>& lightLevels);

    /// The shadow moments depend on the scene, the light, the map size and the filter (its
    /// format and formula), not on the camera: a frame that changes only the camera (every
    /// orbiting client) reuses them.
    struct MomentsKey {
        std::uint64_t scene = 0;
        int size = 0;
        float filter = 0, exponent = 0;  ///< exponent: EVSM's, 0 for VSM (it does not use it)
        glm::mat4 lightViewProj{0.0f};
        bool computeRaster = false;
        std::vector<int> levels;
        bool operator==(const MomentsKey&) const = default;
    };
    MomentsKey mMomentsKey;
    MomentsKey momentsKey(const FrameContext& frame, const std::vector<int>& lightLevels) const;
    /// The sky-visibility maps depend on the scene and the direction set alone.
    struct SkyMapsKey {
        std::uint64_t scene = 0;
        int directions = 0, size = 0;
        glm::vec4 centreRadius{0.0f};
        bool operator==(const SkyMapsKey&) const = default;
    };
    SkyMapsKey mSkyMapsKey;

    gl::Buffer mFrameUbo, mSkyUbo;
    gl::Texture mNoise, mEnvBrdf;
    ComputeRaster mRaster;
    GBufferPass mGBuffer;
    ShadowMomentsPass mMoments;
    SkyVisibilityPass mSkyMaps;
    LightCullPass mLightCull;
    ScreenPass mShadow, mSkyOcclusion, mSkyOcclusionUp, mDiffuse, mSpecular, mReflection,
        mComposite, mSsaoRaw, mSsao, mGrade, mFinal;
    ScreenPass mView;  ///< the 8-bit display view of a stage (not a row: runs per stage read back)
    bool mMomentsReused = false;
    bool mCacheMoments = true;
    std::uint64_t mTrianglesDrawn = 0;
};

}  // namespace bodhi::render
