#pragma once
// Stages 1-2: the G-buffer. Writes depth (D24S8: z/w, as the original demo), normals (RGBA16F:
// world normal after normal + relief mapping, w roughness) and albedo (RGBA16F: rgb, a F0).
#include "renderer/SceneGpu.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {

class GBufferPass {
public:
    GBufferPass();
    void resize(int width, int height);
    void execute(const SceneGpu& scene);
    const gl::Texture& depth() const { return mDepth; }
    const gl::Texture& normals() const { return mNormals; }
    const gl::Texture& albedo() const { return mAlbedo; }

private:
    gl::Program mProgram;
    gl::Texture mDepth{gl::NoCreate}, mNormals{gl::NoCreate}, mAlbedo{gl::NoCreate};
    gl::Framebuffer mFbo{gl::NoCreate};
};

}  // namespace bodhi::render
