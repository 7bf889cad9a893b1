#pragma once
// The CPU reference (Embree 3): ground truth for the three approximations the renderer makes.
//   shadow  <- binary visibility of the sun along one ray per pixel (exact for a directional light)
//   ssao    <- cosine-weighted hemisphere rays of length R with the SSAO kernel's falloff
//   diffuse <- SH9 irradiance replaced by brute-force integration of the sky
// It starts from the renderer's own G-buffer (depth + normals read back as EXR) so that both
// sides shade exactly the same surface points with the same normals.
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "accuracy/Metrics.h"
#include "protocol/FrameImage.h"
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
GBuffer gbufferFromFrame(const protocol::FrameImage& frame, const glm::mat4& invViewProj);

/// One channel of a stage's raw float data (rows top to bottom), or all of RGB (channels = 3).
Image stageImage(const protocol::FrameImage& frame, protocol::Stage stage, int channels = 1);

/// Embree device + scene over the same world-space triangles the renderer draws.
class RayScene {
public:
    explicit RayScene(const scene::Scene& scene, int threads = 2);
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

/// Expected occlusion of one SSAO sample against an occluder at d / R along its direction: the
/// probability that a kernel sample lies beyond the hit, for the kernel of ssaoKernel() in the
/// limit of many samples (|s| = u * mix(0.1, 1, t^2), u and t uniform). 1 at 0, 0 at 1.
float ssaoFalloff(float distanceOverRadius);

/// Sky irradiance E(n) by brute force (scene::IrradianceIntegrator over the sky box-filtered to
/// 512 texels across) tabulated over a width x height lat-long grid of normals whose first and
/// last rows are the poles, and interpolated bilinearly: the integral is smooth in n, so a table
/// of tens of thousands of normals replaces millions of per-pixel integrals. maxRelativeError()
/// and meanRelativeError() state what the table costs in accuracy, measured against brute force
/// over every texel at the six axis directions and 250 fixed random normals (the mean weighted
/// by E, as the diffuse score is).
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
    int aoRays = 256;        ///< per pixel, rounded to a square for jittered strata
    float aoRadius = 0.35f;  ///< view units (the SSAO radius it is the truth for)
    int threads = 2;
    std::uint64_t seed = 7;
    bool progress = true;  ///< progress lines on stderr
    /// What the final term is scored against: 0, the renderer's own top-quality frame (which
    /// measures convergence, not correctness, and cannot credit supersampling); N > 0, the
    /// path-traced direct-lighting truth (PathTracer.h) at N samples a pixel.
    int finalTruthSpp = 0;
};

struct Reference {
    Image shadow;      ///< 1 = sun visible
    Image ao;          ///< ambient visibility, 1 = open (what the ssao stage holds)
    Image irradiance;  ///< RGB, brute-force sky irradiance at the pixel's normal
    Mask geometry;
    double aoStdErrMean =
        0.0;  ///< mean per-pixel standard error of `ao` (strata ignored: upper bound)
    double aoStdErrMax = 0.0;
    double irradianceMaxRelError = 0.0;
    double irradianceMeanRelError = 0.0;
    double seconds = 0.0;
};

/// Traces the reference for every geometry pixel of `gbuffer`. `sunDir` points towards the sun.
/// `env` may be null when only shadow and AO are wanted.
Reference traceReference(const RayScene& rays, const GBuffer& gbuffer, glm::vec3 sunDir,
                         const IrradianceTable* env, const ReferenceOptions& options);
/// Only the AO (for the radius sweep, where the shadow and sky truth do not change).
Image traceAo(const RayScene& rays, const GBuffer& gbuffer, const ReferenceOptions& options,
              double* stdErrMean = nullptr);

/// The truth for the diffuse stage: the renderer's diffuse (albedo x E_map / pi) with E_map, its
/// irradiance map's value (the CPU twin of the GPU lookup), replaced by the brute-force
/// irradiance, i.e. diffuse * E_ref / E_map per channel.
Image diffuseTruth(const Image& gpuDiffuse, const GBuffer& gbuffer, const scene::IrradianceMap& map,
                   const Image& irradiance);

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
