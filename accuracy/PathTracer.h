#pragma once
// The path-traced ground truth of the final image (Embree 3). Same scene, camera, sun, point
// lights, sky and display transform as the renderer; the material model is glTF 2.0's
// metallic-roughness BRDF written from its specification (GltfBrdf.h), not the renderer's shading
// functions, with the textures sampled bilinearly at full resolution. Where the frame has relief
// mapping on, Bodhi's height maps are traced as displaced geometry (Relief.h): the surface
// relief mapping approximates, with its silhouettes and the shadows it casts on itself. Light
// transport:
//   sun          one shadow ray per sample (a directional light, as in the renderer)
//   point lights a shadow ray to each light in range (the renderer stylises them through the
//                sun's visibility instead)
//   sky          importance-sampled from a 2D CDF over the lat-long EXR, combined with BRDF
//                sampling by multiple importance sampling (power heuristic), with visibility
//   emission     emissive surfaces add their radiance where a path meets them
//   pixels       jittered samples over the pixel footprint (the truth is anti-aliased)
//   bounces      1 = direct lighting only (what the renderer models); n > 1 adds n - 1 bounces
//                of interreflection.
// Not traced: alpha cut-outs and blending (such scenes are refused by name) and glTF occlusion
// textures (the truth traces occlusion instead of reading it).
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "accuracy/Metrics.h"
#include "accuracy/Reference.h"
#include "accuracy/Relief.h"
#include "renderer/FrameSetup.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/Scene.h"

namespace bodhi::accuracy {

struct PathOptions {
    int samplesPerPixel = 64;
    int bounces = 1;  ///< path vertices that gather light; 1 = direct lighting only
    int threads = 2;
    std::uint64_t seed = 11;
    bool specular = true;  ///< false: Lambert only, no Fresnel layer (furnace, irradiance tests)
    bool progress = true;  ///< progress lines on stderr
};

struct PathImage {
    Image radiance;  ///< linear HDR RGB before exposure, rows top to bottom
    /// The same estimate from the even and the odd samples apart: their difference measures the
    /// truth's own noise (see halfPsnr()).
    Image evenHalf, oddHalf;
    double seconds = 0.0;
    std::size_t droppedSamples = 0;  ///< non-finite samples discarded (should be 0)
    ReliefStats relief;              ///< the height fields traced as geometry (Relief.h)
};

/// Importance sampling of a lat-long sky: a 2D piecewise-constant CDF over texels weighted by
/// luminance x sin(theta), so the sampled density is proportional to the radiance per solid
/// angle. The radiance it integrates is the piecewise-constant texel value (radiance()).
class SkySampler {
public:
    explicit SkySampler(const scene::LatLong& sky);
    /// A direction for uniforms (u1, u2) in [0, 1); pdf in solid angle (0 if the sky is black).
    glm::vec3 sample(float u1, float u2, float& pdf) const;
    float pdf(glm::vec3 dir) const;
    glm::vec3 radiance(glm::vec3 dir) const;
    bool black() const { return mTotal <= 0.0; }

private:
    const scene::LatLong& mSky;
    std::vector<double> mRowCdf;  ///< height + 1 entries
    std::vector<double> mColCdf;  ///< height x (width + 1)
    std::vector<float> mWeight;   ///< luminance x sin(theta) per texel
    double mTotal = 0.0;
};

/// Per-term truths at each pixel's first hit, traced through the pixel's centre with the tracer's
/// own geometry and glTF BRDF: what the renderer's `specular` and `reflection` stages and its
/// point lights hold, in the same units (linear radiance before exposure, no material occlusion
/// texture).
struct TermOptions {
    int skyRays = 256;  ///< shadow rays a pixel for the reflection truth (half lobe, half sky)
    int threads = 2;
    std::uint64_t seed = 13;
};

struct TermTruths {
    /// The sun's radiance x its traced visibility x the specular part of the glTF BRDF x N.L.
    Image specular;
    /// The sky's radiance x its traced visibility integrated over the specular part of the glTF
    /// BRDF x N.L: GGX lobe samples and sky samples combined by multiple importance sampling.
    Image reflection;
    /// The reflection estimate from the even and the odd sample pairs apart (its own noise).
    Image reflectionEven, reflectionOdd;
    /// The point lights in range: each light's radiance x the whole glTF BRDF x N.L x a traced
    /// shadow ray to the light (the renderer shadows them through the sun's visibility instead).
    Image pointLights;
    Mask hit;  ///< the pixel's centre ray meets the scene
    double seconds = 0.0;
};

class PathTracer {
public:
    /// `rays` must trace the same `scene`; both and `sky` must outlive the tracer.
    PathTracer(const scene::Scene& scene, const RayScene& rays, const scene::LatLong& sky);
    ~PathTracer();
    PathTracer(const PathTracer&) = delete;
    PathTracer& operator=(const PathTracer&) = delete;

    /// Renders the frame `setup` describes (viewport, camera, sun, point lights, and relief
    /// mapping's depth: the height fields are displaced, once per depth, on first use).
    PathImage render(const render::FrameSetup& setup, const PathOptions& options) const;
    /// The specular and reflection truths of the frame `setup` describes (relief mapping's height
    /// fields displaced as render() does).
    TermTruths terms(const render::FrameSetup& setup, const TermOptions& options) const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// A score's value at infinitely many samples a pixel from its values at increasing counts.
/// The truth's noise variance falls as 1/n and, small, moves the score in proportion: the last
/// three points at doubling counts fit a - b r^k (Aitken's delta-squared, r the ratio of
/// successive gains, used when 0 < r < 0.95); else the last two fit a - b / n.
struct ConvergedEstimate {
    double value = 0.0;
    std::string method;  ///< which points and which fit, in words
};
ConvergedEstimate extrapolateConverged(const std::vector<std::pair<int, double>>& scoreAtSpp);

/// The renderer's display transform (toneMapGrade, sRGB) of a linear HDR image, quantised to 8
/// bits like the final stage: RGB in 0..1.
Image displayImage(const Image& radiance, float exposure);
/// PSNR between the display images of the two halves: the truth's noise. The full average's
/// own noise is about 6 dB lower than the halves' difference (half the variance of each, and
/// the difference has twice the variance of one half).
double halfPsnr(const PathImage& image, float exposure);

}  // namespace bodhi::accuracy
