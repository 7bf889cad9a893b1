#pragma once
// The environment on the GPU: the lat-long sky itself (the background), an RGBA16F cube map
// whose mips hold the sky over GGX lobes of growing alpha (the reflection's level, picked by
// roughness: specularCubeLod in ShadingMath.h), the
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
    /// Sky occlusion's n directions (scene::sphereDirections(n)) and the power of the sky
    /// nearest each (radiance x solid angle), made on first use per n.
    struct Directions {
        std::vector<glm::vec3> dirs, powers;
    };
    const Directions& directions(int n);

    /// The sky box-filtered to scene::kIrradianceSourceWidth texels across (what the irradiance
    /// map integrates and directions() splits).
    std::unique_ptr<const scene::IrradianceIntegrator> coarse;
    std::map<int, Directions> split;
};

inline constexpr int kSkyCubeSize = 256;

/// The reflection's cube of `env`: gpu::kSpecularCubeLevels levels, level k the sky over the GGX
/// lobe of alpha gpu::specularCubeAlpha(k) (`prefilter`: sky_prefilter.comp), `cubeSize` texels
/// across (raised to 2^(levels - 1), so that every level has a texel). Binds the source to
/// gpu::kTexSky while it runs.
gl::Texture prefilterSpecularCube(const scene::LatLong& env, gl::Program& prefilter,
                                  int cubeSize = kSkyCubeSize);

SkyGpu uploadSky(const scene::LatLong& env, gl::Program& prefilter, int cubeSize = kSkyCubeSize);

}  // namespace bodhi::render
