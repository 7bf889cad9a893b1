#pragma once
// FrameDesc + scene + environment -> the per-frame uniform block and point lights. GL-free, so the
// camera, light fitting and sample kernels are unit-tested without a GPU.
#include <array>
#include <optional>
#include <vector>

#include "core/FrameDesc.h"
#include "renderer/gpu/Shared.h"
#include "renderer/scene/Lod.h"
#include "renderer/scene/Scene.h"

namespace bodhi::render {

struct FrameSetup {
    gpu::FrameUniforms uniforms{};
    std::vector<gpu::PointLight> lights;
    core::Camera camera;  ///< the camera actually used (the desc's or the framing one)
    /// Maps the light's ndc z to the linear light depth the moments store: z * x + y.
    glm::vec2 shadowDepthMap{1.0f, 0.0f};
    /// How the camera and the shadow map turn scene units into pixels (level-of-detail choice).
    scene::LodView cameraLod, lightLod;
    float lodPixels =
        0.0f;  ///< quality.lod_pixels: target triangle area in pixels (0: full detail)
    int outputWidth = 0, outputHeight = 0;  ///< the asked size (the viewport is the render size)
    /// The sub-pixel offset of every sample in render pixels (temporal frames; else 0), and the
    /// view-projection without it (uniforms.viewProj has it).
    glm::vec2 jitter{0.0f};
    glm::mat4 viewProjUnjittered{1.0f};
};

/// The sub-pixel jitter of temporal frame `index`: the Halton (2, 3) point of index % phases + 1,
/// centred, in render pixels ([-0.5, 0.5) each axis).
glm::vec2 temporalJitter(std::uint64_t index, int phases = 8);

/// The camera that frames `focus` (the model) when the desc gives none.
core::Camera framingCamera(const scene::Bounds& focus);

/// The power of ten nearest the focus radius (1 for a model about a unit in size): lengths the
/// quality knobs give in view units (SSAO radius) are scaled by it, so a 1 mm model and a 1 km
/// model get the same look as the default scene. Steps by decades so the default is untouched.
float sceneScale(const scene::Bounds& focus);

/// The focus radius of the default scene (its model, the ground excluded): the model size for
/// which the point-light knobs (point_lights.radius, .intensity) are given.
inline constexpr float kPointLightUnitRadius = 1.172789f;
/// The length unit of a scene's point lights: its focus radius over kPointLightUnitRadius. Each
/// light's range is point_lights.radius in it and its falloff is evaluated in it
/// (PointLight::color.w), so the lights follow the model continuously, unlike sceneScale().
float pointLightUnit(float focusRadius);

/// How much sharper (in mip levels, log2) than its own pixels an accumulated temporal frame reads
/// the material textures: each frame's sample is jittered inside its pixel, so the history
/// integrates texture detail finer than one pixel, as supersampling does; a lookup at the pixel's
/// own mip level would average away (the normal map above all: normals averaged before shading)
/// what the history could have resolved. An upscaled frame adds log2(render_scale), the detail of
/// the output's pixels. -2 reads the level a 4x4 supersampled frame does; measured against the
/// path-traced truth (docs/bench/2026-12-24-accuracy-texture-lod-bias.md).
inline constexpr float kAccumulatedTextureLodBias = -2.0f;

/// `jitter`: the frame's sample offset when it joins a temporal history (temporalJitter), nullopt
/// for a frame of its own (not jittered, textures at their own level).
FrameSetup makeFrameSetup(const core::FrameDesc& desc, const scene::Bounds& sceneBounds,
                          const scene::Bounds& focus, const std::array<glm::vec3, 9>& sh,
                          float shadowMapSize, std::optional<glm::vec2> jitter = std::nullopt);

/// Sky occlusion's block for `q` (on, directions, map size) over the scene's bounding sphere:
/// `dirs` (q.skyOcclusionDirections unit vectors, SkyGpu::directions) each with a map basis and
/// `powers`, the sky's power nearest each; off where either count differs. The normal offset is
/// a texel and a half of the map, the depth bias one texel. Allocates nothing (per frame).
gpu::SkyOcclusionUniforms skyOcclusionUniforms(const core::Quality& q,
                                               const scene::Bounds& sceneBounds,
                                               const std::vector<glm::vec3>& dirs,
                                               const std::vector<glm::vec3>& powers);

/// The sun shadow map's footprint in light-view xy (the light looks at the scene's centre).
struct ShadowFootprint {
    glm::vec2 center{0.0f};
    float side = 0.0f;  ///< square, in scene units
};
/// The footprint of quality.shadow_fit = view: the light-space rectangle of the camera frustum
/// (cut to the depths where the scene's box lies) and of the box, intersected; as a square whose
/// side is the whole scene's (2 x sceneRadius) over a whole number of quarter octaves, centred on
/// its own texel grid. The whole scene's footprint where the view sees none of it.
ShadowFootprint fitShadowToView(const glm::mat4& lightView, float sceneRadius,
                                const scene::Bounds& scene, glm::vec3 eye, glm::vec3 target,
                                glm::vec3 up, float fovDeg, float aspect, float nearPlane,
                                float farPlane, float mapSize);

/// Progressive Poisson disk (best-candidate, fixed seed): every prefix of n taps is itself well
/// spread, so the tap count can be a knob. All taps lie inside the unit disk.
const std::array<glm::vec2, gpu::kMaxPoissonTaps>& poissonDisk();
/// Hemisphere kernel (z up), |s| <= 1, denser near the origin (Chapman's scale), fixed seed.
std::vector<glm::vec3> ssaoKernel(int samples);
/// 4x4 rotation noise (xy unit vectors in the tangent plane), fixed seed.
std::vector<glm::vec2> ssaoNoise();

}  // namespace bodhi::render
