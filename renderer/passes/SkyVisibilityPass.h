#pragma once
// Sky occlusion, part 1 (the sky_visibility row): one orthographic depth map of the scene per
// sky direction (SkyOcclusionUniforms: the directions, the bounding sphere each map covers,
// skyMapCoord in ShadingMath.h), layers of a DEPTH16 array read through a shadow sampler.
// Depends on the scene and the direction set only, so it is drawn once and reused by every
// camera, light and sky (the sky changes only the powers, which the occlusion pass weighs).
// Part 2 is sky_occlusion.glsl, which looks every direction up per pixel.
#include "renderer/PassContext.h"
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {

class SkyVisibilityPass final : public RecordedPass {
public:
    SkyVisibilityPass();
    /// The maps depend on the scene and the direction set alone.
    bool current(const PassContext& ctx) const override { return key(ctx) == mKey; }
    void record(const PassContext& ctx) override;
    void recorded(const PassContext& ctx) override { mKey = key(ctx); }
    const gl::Texture* target(Resource r) const override {
        return r == Resource::SkyVisibility ? &mMaps : nullptr;
    }
    /// Draws `directions` maps of size x size texels; the SkyOcclusionUniforms block must be
    /// bound (kUboSkyOcclusion).
    void execute(const SceneGpu& scene, int directions, int size);
    /// The maps (a 1 x 1 x 1 placeholder until first drawn, so the sampler always has one).
    const gl::Texture& maps() const { return mMaps; }

private:
    struct Key {
        std::uint64_t scene = 0;
        int directions = 0, size = 0;
        glm::vec4 centreRadius{0.0f};
        bool operator==(const Key&) const = default;
    };
    static Key key(const PassContext& ctx);
    Key mKey;
    gl::Program mProgram, mProgramAlpha;
    gl::Texture mMaps{};
    gl::Framebuffer mFbo{};
};

}  // namespace bodhi::render
