#include "renderer/SkyGpu.h"

#include <cmath>

namespace bodhi::render {

SkyGpu uploadSky(const scene::LatLong& env, int cubeSize) {
    SkyGpu sky;
    sky.sh = scene::projectIrradianceSH(env);
    auto faces = scene::latLongToCube(env, cubeSize);
    int levels = 1 + static_cast<int>(std::log2(cubeSize));
    sky.cube = gl::Texture::createCube(GL_RGBA16F, cubeSize, levels);
    for (int f = 0; f < 6; ++f)
        glTextureSubImage3D(sky.cube.get(), 0, 0, 0, f, cubeSize, cubeSize, 1, GL_RGBA, GL_FLOAT,
                            faces.faces[f].data());
    glGenerateTextureMipmap(sky.cube.get());
    glTextureParameteri(sky.cube.get(), GL_TEXTURE_CUBE_MAP_SEAMLESS, GL_TRUE);
    return sky;
}

}  // namespace bodhi::render
