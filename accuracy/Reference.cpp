#include "accuracy/Reference.h"

#include "accuracy/PathTracer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <thread>

#include <unistd.h>

namespace bodhi::accuracy {
namespace {

constexpr float kPi = 3.14159265358979f;

// Ray origins are pushed off the surface by a distance that grows with view depth: the 24-bit
// depth buffer's reconstruction error grows with depth squared over near (about 1e-5 at depth 3
// with the framing camera's near plane); 2e-4 per unit of depth covers it 20-fold while staying
// near 0.2% of the default SSAO radius, so the offset barely biases the AO's hit distances.
float surfaceOffset(float viewDepth) {
    return 1e-5f + 2e-4f * viewDepth;
}

}  // namespace

GBuffer gbufferFromFrame(const core::FrameImage& frame, const glm::mat4& invViewProj) {
    const core::StageImage* depth = nullptr;
    const core::StageImage* normals = nullptr;
    for (const auto& s : frame.stages) {
        if (s.stage == core::Stage::Depth) depth = &s;
        if (s.stage == core::Stage::Normals) normals = &s;
    }
    if (!depth || !normals || depth->rgba32f.empty() || normals->rgba32f.empty())
        throw std::runtime_error("reference: the frame lacks EXR depth and normals stages");
    GBuffer g;
    g.width = depth->rawWidth;
    g.height = depth->rawHeight;
    std::size_t n = std::size_t(g.width) * g.height;
    g.position.resize(n);
    g.normal.resize(n);
    g.viewDepth.resize(n);
    g.geometry.assign(n, 0);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            std::size_t i = std::size_t(y) * g.width + x;
            float z = depth->rgba32f[i * 4];
            g.viewDepth[i] = depth->rgba32f[i * 4 + 1];
            if (z >= 1.0f) continue;  // sky
            // FrameImage rows are top-down; GL's window y (and so NDC y) counts bottom-up.
            int glRow = g.height - 1 - y;
            glm::vec4 ndc((x + 0.5f) / g.width * 2.0f - 1.0f,
                          (glRow + 0.5f) / g.height * 2.0f - 1.0f, z * 2.0f - 1.0f, 1.0f);
            glm::vec4 w = invViewProj * ndc;
            g.position[i] = glm::vec3(w) / w.w;
            glm::vec3 nn(normals->rgba32f[i * 4], normals->rgba32f[i * 4 + 1],
                         normals->rgba32f[i * 4 + 2]);
            float len = glm::length(nn);
            if (!(len > 1e-6f)) continue;
            g.normal[i] = nn / len;
            g.geometry[i] = 1;
        }
    return g;
}

Image stageImage(const core::FrameImage& frame, core::Stage stage, int channels) {
    for (const auto& s : frame.stages) {
        if (s.stage != stage) continue;
        if (s.rgba32f.empty())
            throw std::runtime_error("stage '" + std::string(core::stageName(stage)) +
                                     "' has no float data (render with ImageFormat::Exr)");
        Image img(s.rawWidth, s.rawHeight, channels);
        for (std::size_t p = 0; p < img.pixels(); ++p)
            for (int c = 0; c < channels; ++c) img.data[p * channels + c] = s.rgba32f[p * 4 + c];
        return img;
    }
    throw std::runtime_error("stage '" + std::string(core::stageName(stage)) +
                             "' not in frame");
}

struct RayScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::vector<glm::vec4> vertices;  // padded: Embree reads 16 bytes for the last vertex
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

RayScene::RayScene(const scene::Scene& s, int threads, BvhBuild build)
    : mImpl(std::make_unique<Impl>()) {
    std::string config = "threads=" + std::to_string(std::max(threads, 1));
    mImpl->device = rtcNewDevice(config.c_str());
    if (!mImpl->device) throw std::runtime_error("reference: rtcNewDevice failed");
    mImpl->scene = rtcNewScene(mImpl->device);
    rtcSetSceneBuildQuality(
        mImpl->scene, build == BvhBuild::Fast ? RTC_BUILD_QUALITY_MEDIUM : RTC_BUILD_QUALITY_HIGH);
    for (const auto& v : s.vertices) mImpl->vertices.emplace_back(v.position, 0.0f);
    RTCGeometry geom = rtcNewGeometry(mImpl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                               mImpl->vertices.data(), 0, sizeof(glm::vec4),
                               mImpl->vertices.size());
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, s.indices.data(),
                               0, 3 * sizeof(std::uint32_t), s.indices.size() / 3);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(mImpl->scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(mImpl->scene);
    if (rtcGetDeviceError(mImpl->device) != RTC_ERROR_NONE)
        throw std::runtime_error("reference: Embree could not build the scene");
}

RayScene::~RayScene() = default;

namespace {
RTCRay makeRay(glm::vec3 o, glm::vec3 d, float tFar) {
    RTCRay r{};
    r.org_x = o.x, r.org_y = o.y, r.org_z = o.z;
    r.dir_x = d.x, r.dir_y = d.y, r.dir_z = d.z;
    r.tnear = 0.0f;
    r.tfar = tFar;
    r.mask = 0xFFFFFFFFu;
    r.flags = 0;
    return r;
}
}  // namespace

bool RayScene::occluded(glm::vec3 origin, glm::vec3 dir, float tFar) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay ray = makeRay(origin, dir, tFar);
    rtcOccluded1(mImpl->scene, &ctx, &ray);
    return ray.tfar < 0.0f;  // Embree marks an occluded ray with tfar = -inf
}

namespace {
RTCRayHit closestHit(RTCScene scene, glm::vec3 origin, glm::vec3 dir, float tFar) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    rh.ray = makeRay(origin, dir, tFar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    return rh;
}
}  // namespace

float RayScene::hitDistance(glm::vec3 origin, glm::vec3 dir, float tFar) const {
    const RTCRayHit rh = closestHit(mImpl->scene, origin, dir, tFar);
    return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? std::numeric_limits<float>::infinity()
                                                    : rh.ray.tfar;
}

bool RayScene::intersect(glm::vec3 origin, glm::vec3 dir, float tFar, Hit& hit) const {
    const RTCRayHit rh = closestHit(mImpl->scene, origin, dir, tFar);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit.t = rh.ray.tfar;
    hit.triangle = rh.hit.primID;
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
    return true;
}

namespace {
std::atomic<ProgressMode> gProgressMode{ProgressMode::Auto};
}

void setProgressMode(ProgressMode mode) {
    gProgressMode = mode;
}

void parallelFor(int count, int threads, const std::string& label,
                 const std::function<void(int)>& fn) {
    std::atomic<int> next{0}, done{0};
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    const bool tty = isatty(fileno(stderr)) != 0;
    const bool report = !label.empty() && (tty || gProgressMode == ProgressMode::Always);
    auto worker = [&](bool reports) {
        int lastTenth = 0;
        auto lastDraw = start;
        for (int i; (i = next.fetch_add(1)) < count;) {
            fn(i);
            const int d = done.fetch_add(1) + 1;
            if (!reports || !report || d == count) continue;  // the last line comes after join
            const auto now = Clock::now();
            const int tenth = 10 * d / count;
            // A terminal gets the line redrawn in place at most 5 times a second; a pipe or a
            // file one line per tenth, so a log stays short.
            if (tty ? now - lastDraw < std::chrono::milliseconds(200) : tenth == lastTenth)
                continue;
            lastDraw = now;
            lastTenth = tenth;
            const double s = std::chrono::duration<double>(now - start).count();
            const double eta = s / d * (count - d);
            std::fprintf(stderr, "%s  %s: %d/%d (%3d%%) %.1f s, ETA %.1f s%s", tty ? "\r" : "",
                         label.c_str(), d, count, 100 * d / count, s, eta, tty ? "\033[K" : "\n");
        }
    };
    {
        std::vector<std::jthread> pool;
        for (int t = 1; t < std::max(threads, 1); ++t) pool.emplace_back(worker, false);
        worker(true);
    }
    if (report)
        std::fprintf(stderr, "%s  %s: %d/%d (100%%) %.1f s%s\n", tty ? "\r" : "", label.c_str(),
                     count, count, std::chrono::duration<double>(Clock::now() - start).count(),
                     tty ? "\033[K" : "");
}

Image traceAo(const RayScene& rays, const GBuffer& g, const ReferenceOptions& o,
              double* stdErrMean) {
    Image ao(g.width, g.height, 1, 1.0f);
    std::vector<double> stdErr(g.position.size(), 0.0);
    const int side = std::max(1, int(std::lround(std::sqrt(double(o.aoRays)))));
    const int n = side * side;
    parallelFor(g.height, o.threads, o.progress ? "reference ao" : "", [&](int y) {
        for (int x = 0; x < g.width; ++x) {
            std::size_t i = std::size_t(y) * g.width + x;
            if (!g.geometry[i]) continue;
            Rng rng(o.seed * 0x100000001B3ull + i);
            glm::vec3 nrm = g.normal[i], t, b;
            orthonormalBasis(nrm, t, b);
            glm::vec3 origin = g.position[i] + nrm * surfaceOffset(g.viewDepth[i]);
            double sum = 0.0, sum2 = 0.0;
            for (int k = 0; k < n; ++k) {
                // Jittered strata over the unit square, mapped to cosine-weighted directions.
                float u1 = (float(k % side) + rng.uniform()) / side;
                float u2 = (float(k / side) + rng.uniform()) / side;
                float r = std::sqrt(u2), phi = 2.0f * kPi * u1;
                glm::vec3 d = t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
                              nrm * std::sqrt(std::max(0.0f, 1.0f - u2));
                // Visibility within the radius: a ray that meets a surface before R is blocked.
                double occ = rays.occluded(origin, d, o.aoRadius) ? 1.0 : 0.0;
                sum += occ;
                sum2 += occ * occ;
            }
            double mean = sum / n, var = std::max(0.0, sum2 / n - mean * mean);
            ao.data[i] = float(1.0 - mean);
            stdErr[i] = std::sqrt(var / std::max(n - 1, 1));
        }
    });
    if (stdErrMean) {
        double s = 0.0;
        std::size_t c = 0;
        for (std::size_t i = 0; i < stdErr.size(); ++i)
            if (g.geometry[i]) s += stdErr[i], ++c;
        *stdErrMean = c ? s / c : 0.0;
    }
    return ao;
}

Reference traceReference(const RayScene& rays, const GBuffer& g, glm::vec3 sunDir,
                         const ReferenceOptions& o) {
    auto t0 = std::chrono::steady_clock::now();
    Reference ref;
    ref.geometry = g.geometry;
    ref.shadow = Image(g.width, g.height, 1, 1.0f);
    sunDir = glm::normalize(sunDir);
    parallelFor(g.height, o.threads, o.progress ? "reference shadow+sky" : "", [&](int y) {
        for (int x = 0; x < g.width; ++x) {
            std::size_t i = std::size_t(y) * g.width + x;
            if (!g.geometry[i]) continue;
            glm::vec3 origin = g.position[i] + g.normal[i] * surfaceOffset(g.viewDepth[i]);
            // A directional light has one direction: a single ray is the exact visibility of
            // the pixel centre, so this term of the reference has no noise.
            bool blocked = rays.occluded(origin, sunDir, std::numeric_limits<float>::infinity());
            ref.shadow.data[i] = blocked ? 0.0f : 1.0f;
        }
    });
    ref.ao = traceAo(rays, g, o, &ref.aoStdErrMean);
    // Per-pixel worst case of the AO estimate's standard error: a Bernoulli-like variable in
    // [0, 1] has variance <= 1/4.
    ref.aoStdErrMax = 0.5 / std::sqrt(double(std::max(o.aoRays - 1, 1)));
    ref.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ref;
}

void traceSkyLight(const RayScene& rays, const GBuffer& g, const SkySampler& sky,
                   const ReferenceOptions& o, Reference& ref) {
    ref.skyLight = Image(g.width, g.height, 3, 0.0f);
    ref.skyOpen = Image(g.width, g.height, 3, 0.0f);
    ref.skyVisibility = Image(g.width, g.height, 3, 1.0f);
    std::vector<double> halfDiff(g.position.size(), 0.0);
    // Pairs of rays (one from the sky's density, one cosine-weighted), each kind on jittered
    // strata of the unit square; the pairs alternate between two halves whose difference
    // measures the estimate's own noise.
    const int pairs = std::max(2, o.skyRays / 2);
    const int side = std::max(1, int(std::sqrt(double(pairs))));
    parallelFor(g.height, o.threads, o.progress ? "reference sky light" : "", [&](int y) {
        for (int x = 0; x < g.width; ++x) {
            std::size_t i = std::size_t(y) * g.width + x;
            if (!g.geometry[i]) continue;
            Rng rng(o.seed * 0x2545F4914F6CDD1Dull + i);
            const glm::vec3 nrm = g.normal[i];
            glm::vec3 t, b;
            orthonormalBasis(nrm, t, b);
            const glm::vec3 origin = g.position[i] + nrm * surfaceOffset(g.viewDepth[i]);
            glm::dvec3 lit[2] = {glm::dvec3(0.0), glm::dvec3(0.0)};
            glm::dvec3 open[2] = {glm::dvec3(0.0), glm::dvec3(0.0)};
            auto stratum = [&](int j, float& u1, float& u2) {
                if (j < side * side) {
                    u1 = (float(j % side) + rng.uniform()) / side;
                    u2 = (float(j / side) + rng.uniform()) / side;
                } else {
                    u1 = rng.uniform(), u2 = rng.uniform();
                }
            };
            for (int j = 0; j < pairs; ++j)
                for (int kind = 0; kind < 2; ++kind) {
                    float u1, u2, pSky = 0.0f;
                    stratum(j, u1, u2);
                    glm::vec3 d;
                    if (kind == 0) {
                        if (sky.black()) continue;
                        d = sky.sample(u1, u2, pSky);
                    } else {
                        const float r = std::sqrt(u2), phi = 2.0f * kPi * u1;
                        d = t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
                            nrm * std::sqrt(std::max(0.0f, 1.0f - u2));
                        pSky = sky.pdf(d);
                    }
                    const float c = glm::dot(nrm, d);
                    if (c <= 0.0f) continue;
                    // One density for both kinds: their mixture (each kind draws half the rays).
                    const double p =
                        sky.black() ? double(c) / kPi : 0.5 * pSky + 0.5 * double(c) / kPi;
                    if (!(p > 0.0)) continue;
                    const glm::dvec3 e = glm::dvec3(sky.radiance(d)) * (double(c) / p);
                    const int half = j & 1;
                    open[half] += e;
                    if (!rays.occluded(origin, d, std::numeric_limits<float>::infinity()))
                        lit[half] += e;
                }
            const double n = 2.0 * pairs;
            double diff = 0.0;
            for (int c = 0; c < 3; ++c) {
                const double l = lit[0][c] + lit[1][c], op = open[0][c] + open[1][c];
                ref.skyLight.data[i * 3 + c] = float(l / n);
                ref.skyOpen.data[i * 3 + c] = float(op / n);
                ref.skyVisibility.data[i * 3 + c] = op > 0.0 ? float(std::min(l / op, 1.0)) : 1.0f;
                const double v0 = open[0][c] > 0 ? lit[0][c] / open[0][c] : 1.0;
                const double v1 = open[1][c] > 0 ? lit[1][c] / open[1][c] : 1.0;
                diff += std::abs(v0 - v1) / 3.0;
            }
            halfDiff[i] = diff;
        }
    });
    // The full estimate's standard error from its halves: sd(full) = sd(v0 - v1) / 2, and
    // E|X| = sd sqrt(2 / pi) for a normal X.
    double s = 0.0;
    std::size_t c = 0;
    for (std::size_t i = 0; i < halfDiff.size(); ++i)
        if (g.geometry[i]) s += halfDiff[i], ++c;
    ref.skyVisibilityStdErrMean = c ? s / c * 0.5 * std::sqrt(kPi / 2.0) : 0.0;
}

}  // namespace bodhi::accuracy
