#pragma once
// The environment on the GPU: the lat-long sky itself (the background), an RGBA16F cube map
// with mips (roughness picks the reflection's level), the
// irradiance map the diffuse stage samples (scene::IrradianceMap, RGBA32F, bilinear) and the SH9
// coefficients the point lights' sky tint uses, all made once per environment; and, for sky
// occlusion, the sky's power split among a set of directions (made once per set size).
#include <array>
#include <map>
#include <memory>
#include <vector>

#include "renderer/gl/Gl.h"
#include "renderer/scene/Environment.h"

namespace bodhi::render {

struct SkyGpu {
    gl::Texture cube{};
    gl::Texture irradiance{};
    /// The lat-long sky at its own size, RGBA16F, u repeating and v clamped: the background.
    gl::Texture background{};
    std::array<glm::vec3, 9> sh{};
    /// The power of the sky nearest each of scene::sphereDirections(n) (radiance x solid angle).
    const std::vector<glm::vec3>& directionPowers(int n);

    /// The sky box-filtered to kSkyPowerWidth texels across (what directionPowers splits).
    std::shared_ptr<const scene::IrradianceIntegrator> coarse;
    std::map<int, std::vector<glm::vec3>> powers;
};

inline constexpr int kSkyCubeSize = 256;
inline constexpr int kSkyPowerWidth = 128;

SkyGpu uploadSky(const scene::LatLong& env, int cubeSize = kSkyCubeSize);

}  // namespace bodhi::render
