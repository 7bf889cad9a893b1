#pragma once
// The environment on the GPU: an RGBA16F cube map with mips (roughness picks the level), the
// irradiance map the diffuse stage samples (scene::IrradianceMap, RGBA32F, bilinear) and the SH9
// coefficients the point lights' sky tint uses, all made once per environment.
#include <array>

#include "renderer/gl/Gl.h"
#include "renderer/scene/Environment.h"

namespace bodhi::render {

struct SkyGpu {
    gl::Texture cube{};
    gl::Texture irradiance{};
    std::array<glm::vec3, 9> sh{};
};

inline constexpr int kSkyCubeSize = 256;

SkyGpu uploadSky(const scene::LatLong& env, int cubeSize = kSkyCubeSize);

}  // namespace bodhi::render
