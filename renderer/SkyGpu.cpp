#include "renderer/SkyGpu.h"

#include <algorithm>
#include <cmath>

#include "renderer/gpu/ShadingMath.h"

namespace bodhi::render {

gl::Texture prefilterSpecularCube(const scene::LatLong& env, gl::Program& prefilter,
                                  int cubeSize) {
    // Every level has at least one texel a face.
    cubeSize = std::max(cubeSize, 1 << (gpu::kSpecularCubeLevels - 1));
    // The source: the sky in a cube with box-filtered mips, which the lobe's samples read.
    const auto faces = scene::latLongToCube(env, cubeSize);
    const int sourceLevels = 1 + static_cast<int>(std::log2(cubeSize));
    gl::Texture source = gl::Texture::createCube(GL_RGBA16F, cubeSize, sourceLevels);
    for (int f = 0; f < 6; ++f) source.uploadFace(f, faces.faces[f].data(), GL_RGBA, GL_FLOAT);
    source.generateMipmaps();
    source.setFilter(GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR);
    source.setSeamless();
    gl::Texture cube = gl::Texture::createCube(GL_RGBA16F, cubeSize, gpu::kSpecularCubeLevels);
    cube.setFilter(GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR);
    cube.setSeamless();
    gl::bindTexture(gpu::kTexSky, source);
    for (int level = 0; level < gpu::kSpecularCubeLevels; ++level) {
        const int groups = ((cubeSize >> level) + gpu::kGroupSize - 1) / gpu::kGroupSize;
        gl::bindImageLayers(0, cube, level, GL_WRITE_ONLY);
        prefilter.setInt("uLevel", level);
        gl::dispatch(prefilter, groups, groups, 6);
    }
    return cube;
}

SkyGpu uploadSky(const scene::LatLong& env, gl::Program& prefilter, int cubeSize) {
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
    sky.cube = prefilterSpecularCube(env, prefilter, cubeSize);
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
