#include "accuracy/Reference.h"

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

#include "renderer/shaders/ShadingMath.h"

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

GBuffer gbufferFromFrame(const protocol::FrameImage& frame, const glm::mat4& invViewProj) {
    const protocol::StageImage* depth = nullptr;
    const protocol::StageImage* normals = nullptr;
    for (const auto& s : frame.stages) {
        if (s.stage == protocol::Stage::Depth) depth = &s;
        if (s.stage == protocol::Stage::Normals) normals = &s;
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

Image stageImage(const protocol::FrameImage& frame, protocol::Stage stage, int channels) {
    for (const auto& s : frame.stages) {
        if (s.stage != stage) continue;
        if (s.rgba32f.empty())
            throw std::runtime_error("stage '" + std::string(protocol::stageName(stage)) +
                                     "' has no float data (render with ImageFormat::Exr)");
        Image img(s.rawWidth, s.rawHeight, channels);
        for (std::size_t p = 0; p < img.pixels(); ++p)
            for (int c = 0; c < channels; ++c) img.data[p * channels + c] = s.rgba32f[p * 4 + c];
        return img;
    }
    throw std::runtime_error("stage '" + std::string(protocol::stageName(stage)) +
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

RayScene::RayScene(const scene::Scene& s, int threads) : mImpl(std::make_unique<Impl>()) {
    std::string config = "threads=" + std::to_string(std::max(threads, 1));
    mImpl->device = rtcNewDevice(config.c_str());
    if (!mImpl->device) throw std::runtime_error("reference: rtcNewDevice failed");
    mImpl->scene = rtcNewScene(mImpl->device);
    rtcSetSceneBuildQuality(mImpl->scene, RTC_BUILD_QUALITY_HIGH);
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

float ssaoFalloff(float x) {
    return gpu::ssaoKernelFalloff(x);
}

IrradianceTable::IrradianceTable(const scene::LatLong& env, int width, int height)
    : mWidth(width), mHeight(std::max(height, 2)), mTable(std::size_t(width) * mHeight) {
    // Brute force on a box-filtered copy: the cosine lobe is so smooth that this changes E by
    // far less than the table interpolation does, and the error check below compares against
    // the integral over every texel anyway. Nodes: column x at u = x / width (wrapping), row y
    // at v = y / (height - 1), so the poles are nodes: a texel-centred grid would clamp a normal
    // at the zenith (every flat floor) to a row beside it, off by up to 4% under a low sun.
    const scene::IrradianceIntegrator coarse(env, 512);
    parallelFor(mHeight, 2, "sky irradiance table (brute force)", [&](int y) {
        for (int x = 0; x < width; ++x)
            mTable[std::size_t(y) * width + x] =
                coarse(scene::latLongUvToDir({float(x) / width, float(y) / float(mHeight - 1)}));
    });
    // Checked at the six axis directions (the faces of boxes, the poles) and random normals.
    const scene::IrradianceIntegrator full(env);
    std::vector<glm::vec3> normals = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                      {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    Rng rng(12345);
    for (int i = 0; i < 250; ++i) {
        float z = 2.0f * rng.uniform() - 1.0f, phi = 2.0f * kPi * rng.uniform();
        float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
        normals.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
    double num = 0.0, den = 0.0;
    for (glm::vec3 n : normals) {
        glm::vec3 exact = full(n), approx = (*this)(n);
        for (int c = 0; c < 3; ++c) {
            num += std::abs(double(approx[c]) - exact[c]);
            den += exact[c];
            if (exact[c] > 1e-6f)
                mMaxRelError =
                    std::max(mMaxRelError, double(std::abs(approx[c] - exact[c]) / exact[c]));
        }
    }
    mMeanRelError = den > 0.0 ? num / den : 0.0;
}

glm::vec3 IrradianceTable::operator()(glm::vec3 n) const {
    glm::vec2 uv = scene::dirToLatLongUv(n);
    float fx = uv.x * mWidth, fy = std::clamp(uv.y * (mHeight - 1), 0.0f, float(mHeight - 1));
    int x0 = int(std::floor(fx)), y0 = std::min(int(fy), mHeight - 2);
    float tx = fx - float(x0), ty = fy - float(y0);
    auto at = [&](int x, int y) {
        x = ((x % mWidth) + mWidth) % mWidth;
        return mTable[std::size_t(y) * mWidth + x];
    };
    return glm::mix(glm::mix(at(x0, y0), at(x0 + 1, y0), tx),
                    glm::mix(at(x0, y0 + 1), at(x0 + 1, y0 + 1), tx), ty);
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
                float hit = rays.hitDistance(origin, d, o.aoRadius);
                double occ = std::isfinite(hit) ? ssaoFalloff(hit / o.aoRadius) : 0.0;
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
                         const IrradianceTable* env, const ReferenceOptions& o) {
    auto t0 = std::chrono::steady_clock::now();
    Reference ref;
    ref.geometry = g.geometry;
    ref.shadow = Image(g.width, g.height, 1, 1.0f);
    ref.irradiance = Image(g.width, g.height, 3, 0.0f);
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
            if (env) {
                glm::vec3 e = (*env)(g.normal[i]);
                for (int c = 0; c < 3; ++c) ref.irradiance.data[i * 3 + c] = e[c];
            }
        }
    });
    ref.ao = traceAo(rays, g, o, &ref.aoStdErrMean);
    // Per-pixel worst case of the AO estimate's standard error: a Bernoulli-like variable in
    // [0, 1] has variance <= 1/4.
    ref.aoStdErrMax = 0.5 / std::sqrt(double(std::max(o.aoRays - 1, 1)));
    ref.irradianceMaxRelError = env ? env->maxRelativeError() : 0.0;
    ref.irradianceMeanRelError = env ? env->meanRelativeError() : 0.0;
    ref.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ref;
}

Image diffuseTruth(const Image& gpuDiffuse, const GBuffer& g, const scene::IrradianceMap& map,
                   const Image& irradiance) {
    Image out(gpuDiffuse.width, gpuDiffuse.height, 3, 0.0f);
    for (std::size_t i = 0; i < out.pixels(); ++i) {
        if (!g.geometry[i]) continue;
        glm::vec3 eMap = map(g.normal[i]);
        for (int c = 0; c < 3; ++c) {
            // Where the sky is black the albedo cannot be recovered; such pixels keep the
            // renderer's value (they are rare and dark; counted as zero error).
            float d = gpuDiffuse.data[i * gpuDiffuse.channels + c];
            out.data[i * 3 + c] = eMap[c] > 1e-4f ? d * irradiance.data[i * 3 + c] / eMap[c] : d;
        }
    }
    return out;
}

}  // namespace bodhi::accuracy
