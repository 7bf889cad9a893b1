#pragma once
// The CPU reference (Embree 3): per-term ground truth, from rays alone.
//   shadow        <- binary visibility of the sun along one ray per pixel (exact for a
//                    directional light)
//   ao            <- cosine-weighted visibility within the renderer's scene-scaled radius R: the
//                    share of cosine-weighted rays that meet no surface before R
//   sky light     <- the sky's irradiance past the scene, E = integral of L(w) V(w) cos dw,
//                    traced (PathTracer.h, traceSkyLight), and the sky visibility E / E_open
// The per-term truths are evaluated at the renderer's own surface points (depth + normals read
// back as EXR), so each term's error is that term's alone; what they compute there shares no
// function with the renderer's approximations (tests/accuracy/IndependenceTest.cpp). The final
// image's truth (PathTracer.h) does not start from the G-buffer at all.
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "accuracy/Metrics.h"
#include "core/FrameImage.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/Scene.h"

namespace bodhi::accuracy {

/// SplitMix64: tiny state, so every pixel gets its own stream from (seed, pixel) and results do
/// not depend on how rows are spread over threads.
struct Rng {
    std::uint64_t state;
    explicit Rng(std::uint64_t seed) : state(seed) {}
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    float uniform() { return float(next() >> 40) * (1.0f / 16777216.0f); }  ///< [0, 1)
};

/// Tangent t and bitangent b completing unit n (Duff et al. 2017: branchless, continuous except
/// at n.z = -1 exactly).
inline void orthonormalBasis(glm::vec3 n, glm::vec3& t, glm::vec3& b) {
    float sign = std::copysign(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float c = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
    b = {c, sign + n.y * n.y * a, -n.y};
}

/// World-space surface points of the rasterised frame, rows top to bottom.
struct GBuffer {
    int width = 0;
    int height = 0;
    std::vector<glm::vec3> position;
    std::vector<glm::vec3> normal;  ///< world, unit (after normal mapping)
    std::vector<float> viewDepth;   ///< linear view depth
    Mask geometry;                  ///< 1 = a surface, 0 = sky
};

/// The depth and normals stages of `frame` (rendered with ImageFormat::Exr) turned back into
/// world positions with the frame's inverse view-projection. Throws if a stage is missing.
GBuffer gbufferFromFrame(const core::FrameImage& frame, const glm::mat4& invViewProj);

/// One channel of a stage's raw float data (rows top to bottom), or all of RGB (channels = 3).
Image stageImage(const core::FrameImage& frame, core::Stage stage, int channels = 1);

/// How Embree builds its tree: High (spatial splits) traces fastest; Fast builds in less than
/// half the time, for a scene of millions of triangles traced once (displaced height fields).
enum class BvhBuild { High, Fast };

/// Embree device + scene over the same world-space triangles the renderer draws.
class RayScene {
public:
    explicit RayScene(const scene::Scene& scene, int threads = 2, BvhBuild build = BvhBuild::High);
    ~RayScene();
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;
    bool occluded(glm::vec3 origin, glm::vec3 dir, float tFar) const;
    /// Distance to the nearest hit within tFar, or +infinity.
    float hitDistance(glm::vec3 origin, glm::vec3 dir, float tFar) const;
    struct Hit {
        float t = 0.0f;
        std::uint32_t triangle = 0;  ///< index into Scene::indices / 3
        float u = 0.0f, v = 0.0f;    ///< barycentrics of vertices 1 and 2
    };
    /// The nearest hit within tFar; false on a miss.
    bool intersect(glm::vec3 origin, glm::vec3 dir, float tFar, Hit& hit) const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// Unoccluded sky irradiance E(n) by brute force (the renderer's scene::IrradianceIntegrator over
/// the sky box-filtered to 512 texels across) tabulated over a width x height lat-long grid of
/// normals whose first and last rows are the poles, and interpolated bilinearly: the integral is
/// smooth in n, so a table of tens of thousands of normals replaces millions of per-pixel
/// integrals. maxRelativeError() and meanRelativeError() state what the table costs in accuracy,
/// measured against brute force over every texel at the six axis directions and 250 fixed random
/// normals (the mean weighted by E, as the diffuse score is).
class IrradianceTable {
public:
    explicit IrradianceTable(const scene::LatLong& env, int width = 256, int height = 129);
    glm::vec3 operator()(glm::vec3 n) const;
    double maxRelativeError() const { return mMaxRelError; }
    double meanRelativeError() const { return mMeanRelError; }

private:
    int mWidth, mHeight;
    std::vector<glm::vec3> mTable;
    double mMaxRelError = 0.0, mMeanRelError = 0.0;
};

struct ReferenceOptions {
    int aoRays = 256;  ///< per pixel, rounded to a square for jittered strata
    /// World units: the renderer's radius, quality.ssao_radius x the scene's scale
    /// (FrameUniforms::ssaoRadius); the Evaluator sets it from the frame's setup.
    float aoRadius = 0.35f;
    int skyRays = 256;  ///< per pixel, for the sky light and sky visibility truth
    int threads = 2;
    std::uint64_t seed = 7;
    bool progress = true;  ///< progress lines on stderr
    /// What the final term is scored against: 0, the renderer's own top-quality frame (which
    /// measures convergence, not correctness, and cannot credit supersampling); N > 0, the
    /// path-traced direct-lighting truth (PathTracer.h) at N samples a pixel.
    int finalTruthSpp = 0;
};

struct Reference {
    Image shadow;  ///< 1 = sun visible
    Image ao;      ///< ambient visibility, 1 = open (what the ssao stage holds)
    /// RGB, the unoccluded sky irradiance at the pixel's normal by the renderer's own brute-force
    /// integrator (IrradianceTable): not a truth of any score, kept for comparing irradiance
    /// methods (tools/irradiance_methods.cpp).
    Image irradiance;
    Image skyLight;       ///< RGB, traced sky irradiance past the scene (skyIntensity 1)
    Image skyOpen;        ///< RGB, the same estimate with no scene in the way
    Image skyVisibility;  ///< luminance(skyLight) / luminance(skyOpen): what sky occlusion is
    double skyVisibilityStdErrMean = 0.0;  ///< its standard error, from two halves of the rays
    Mask geometry;
    double aoStdErrMean =
        0.0;  ///< mean per-pixel standard error of `ao` (strata ignored: upper bound)
    double aoStdErrMax = 0.0;
    double irradianceMaxRelError = 0.0;
    double irradianceMeanRelError = 0.0;
    double seconds = 0.0;
};

/// Traces the shadow and AO truths for every geometry pixel of `gbuffer`. `sunDir` points
/// towards the sun. (The sky light is traceSkyLight's; `irradiance` is filled by the caller.)
Reference traceReference(const RayScene& rays, const GBuffer& gbuffer, glm::vec3 sunDir,
                         const ReferenceOptions& options);
/// Only the AO (for the radius sweep, where the shadow and sky truth do not change).
Image traceAo(const RayScene& rays, const GBuffer& gbuffer, const ReferenceOptions& options,
              double* stdErrMean = nullptr);

class SkySampler;
/// The sky's light at every geometry pixel of `gbuffer` from rays alone: `rays` directions a
/// pixel, half drawn from the sky's radiance (`sky`), half cosine-weighted, combined as one
/// mixture density; each carries L(w) cos(w) / p(w), blocked or not by the scene. Fills
/// ref.skyLight (blocked rays count 0), ref.skyOpen (every ray counts) and ref.skyVisibility
/// (their ratio per channel, 1 where the open sky is black).
void traceSkyLight(const RayScene& rays, const GBuffer& gbuffer, const SkySampler& sky,
                   const ReferenceOptions& options, Reference& ref);

/// Runs fn(i) for i in [0, count) on `threads` threads (work taken row by row from a counter);
/// thread 0 reports `label` progress on stderr when label is non-empty (see ProgressMode).
void parallelFor(int count, int threads, const std::string& label,
                 const std::function<void(int)>& fn);

/// How long CPU work reports progress on stderr: a counter with elapsed time and ETA.
/// Auto (default): a live line redrawn in place when stderr is a terminal, nothing otherwise
/// (logs and CI stay clean). Always (`--progress`): the live line on a terminal, else one line
/// per tenth of the work.
enum class ProgressMode { Auto, Always };
void setProgressMode(ProgressMode mode);

}  // namespace bodhi::accuracy
