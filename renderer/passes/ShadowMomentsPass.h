#pragma once
// Stage 3: variance shadow map moments in light space, RG32F (fp16 would leave a variance bias
// of ~2e-4, PIPELINE.md), at a square size that is a quality knob.
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {

class ShadowMomentsPass {
public:
    ShadowMomentsPass();
    void resize(int size);
    void execute(const SceneGpu& scene);
    const gl::Texture& moments() const { return mMoments; }
    int size() const { return mMoments ? mMoments.width() : 0; }

private:
    gl::Program mProgram;
    gl::Texture mMoments{gl::NoCreate}, mDepth{gl::NoCreate};
    gl::Framebuffer mFbo{gl::NoCreate};
};

}  // namespace bodhi::render
