#pragma once
// Stage 3: shadow-map moments in light space (shadowMomentsFromDepth, ShadingMath.h) at a square
// size that is a quality knob: RG32F for VSM (fp16 would leave a variance bias of ~2e-4), RGBA32F
// for EVSM's 4 moments (its exponential warps need fp32). Two paths write the same moments:
//  - hardware: shadow_moments.vert/.frag through the raster units, derivatives from dFdx/dFdy;
//  - compute: ComputeRaster writes the nearest linear light depth per texel, then
//    shadow_moments_resolve.comp turns depth into moments, derivatives from neighbouring texels.
#include <glm/glm.hpp>

#include "renderer/PassContext.h"
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/passes/ComputeRaster.h"

namespace bodhi::render {

class ShadowMomentsPass final : public RecordedPass {
public:
    ShadowMomentsPass();
    /// The map size and filter of quality (shadow_map_size, shadow_filter).
    void resize(const PassContext& ctx) override;
    /// The moments depend on the scene, the light, the map size and the filter (its format and
    /// formula), not on the camera: a frame that changes only the camera reuses them.
    bool current(const PassContext& ctx) const override { return key(ctx) == mKey; }
    void record(const PassContext& ctx) override;
    void recorded(const PassContext& ctx) override { mKey = key(ctx); }
    const gl::Texture* target(Resource r) const override {
        return r == Resource::ShadowMoments ? &mMoments : nullptr;
    }
    /// fourMoments: RGBA32F (EVSM) instead of RG32F (VSM).
    void resize(int size, bool fourMoments);
    /// emptyMoments: the moments of a texel nothing covers (an occluder at the far end).
    void execute(const SceneGpu& scene, const std::vector<int>& levels,
                 const glm::vec4& emptyMoments);
    /// lightViewProj and the linear-depth mapping as in the frame block (lightDepth.xy) and the
    /// light's orthographic near/far, from which ndc z maps to the stored linear depth.
    void executeCompute(const SceneGpu& scene, const std::vector<int>& levels,
                        const glm::mat4& lightViewProj, glm::vec2 ndcToLinearDepth,
                        ComputeRaster& raster);
    const gl::Texture& moments() const { return mMoments; }
    int size() const { return mMoments ? mMoments.width() : 0; }

private:
    struct Key {
        std::uint64_t scene = 0;
        int size = 0;
        float filter = 0, exponent = 0;  ///< exponent: EVSM's, 0 for VSM (it does not use it)
        glm::mat4 lightViewProj{0.0f};
        bool computeRaster = false;
        std::vector<int> levels;
        bool operator==(const Key&) const = default;
    };
    static Key key(const PassContext& ctx);
    Key mKey;
    gl::Program mProgram, mProgramAlpha;
    gl::Program mResolve, mResolve4;
    gl::Texture mMoments{}, mDepth{};
    gl::Framebuffer mFbo{};
    gl::Buffer mDepthBits{};
};

}  // namespace bodhi::render
