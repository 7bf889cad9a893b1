#include "renderer/SkyGpu.h"

#include <cmath>

namespace bodhi::render {

SkyGpu uploadSky(const scene::LatLong& env, int cubeSize) {
    SkyGpu sky;
    sky.sh = scene::projectIrradianceSH(env);
    // One box-filtered copy of the sky serves the irradiance map and sky occlusion's powers.
    sky.coarse = std::make_unique<scene::IrradianceIntegrator>(env, scene::kIrradianceSourceWidth);
    const scene::IrradianceMap map = scene::projectIrradianceMap(*sky.coarse);
    sky.irradiance = gl::Texture::create2D(GL_RGBA32F, map.width, map.height);
    sky.irradiance.setFilter(GL_LINEAR, GL_LINEAR);
    sky.irradiance.upload(map.texels.data(), GL_RGB, GL_FLOAT);
    sky.background = gl::Texture::create2D(GL_RGBA16F, env.width, env.height);
    sky.background.setFilter(GL_LINEAR, GL_LINEAR);
    sky.background.setWrap(GL_REPEAT, GL_CLAMP_TO_EDGE);
    sky.background.upload(env.texels.data(), GL_RGB, GL_FLOAT);
    auto faces = scene::latLongToCube(env, cubeSize);
    int levels = 1 + static_cast<int>(std::log2(cubeSize));
    sky.cube = gl::Texture::createCube(GL_RGBA16F, cubeSize, levels);
    for (int f = 0; f < 6; ++f) sky.cube.uploadFace(f, faces.faces[f].data(), GL_RGBA, GL_FLOAT);
    sky.cube.generateMipmaps();
    sky.cube.setSeamless();
    return sky;
}

const SkyGpu::Directions& SkyGpu::directions(int n) {
    auto it = split.find(n);
    if (it != split.end()) return it->second;
    Directions d;
    d.dirs = scene::sphereDirections(n);
    d.powers = coarse->directionPowers(d.dirs);
    return split[n] = std::move(d);
}

}  // namespace bodhi::render
