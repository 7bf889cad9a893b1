#include "accuracy/PathTracer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "accuracy/GltfBrdf.h"
#include "accuracy/MaterialTexture.h"
#include "accuracy/Relief.h"
#include "renderer/gpu/ShadingMath.h"

namespace bodhi::accuracy {
namespace {

constexpr float kPi = gltf::kPi;
constexpr float kInf = std::numeric_limits<float>::infinity();

float luminance(glm::vec3 c) {
    return glm::dot(c, glm::vec3(0.2126f, 0.7152f, 0.0722f));
}

using Texture = MaterialTexture;

// The material at a surface point, as the glTF 2.0 metallic-roughness model defines it (plus
// Bodhi's own material extras: a uv scale, a height map that displaces and roughens).
struct Surface {
    glm::vec3 position, normal, geomNormal;  // both normals face the incoming ray
    gltf::Material material;
    glm::vec3 emissive{0.0f};
};

// The BRDF times N.L for every light.
glm::vec3 brdfCos(const Surface& s, glm::vec3 v, glm::vec3 l, bool specular) {
    // Light from below the surface itself reaches no point of it, whatever the shading normal
    // (a normal-mapped plane tilts its normals past the geometric horizon; a ray leaving below
    // a plane with no thickness would see the lower sky through it).
    if (glm::dot(s.geomNormal, l) <= 0.0f) return glm::vec3(0.0f);
    if (!specular) {
        // Lambert alone, no Fresnel layer: the furnace and irradiance tests.
        const float nl = glm::dot(s.normal, l);
        if (nl <= 0.0f) return glm::vec3(0.0f);
        return s.material.baseColor * (1.0f - s.material.metallic) * (nl / kPi);
    }
    return gltf::evaluate(s.material, s.normal, v, l);
}

float specularProbability(const Surface& s, glm::vec3 v, bool specular) {
    return specular ? gltf::specularWeight(s.material, s.normal, v) : 0.0f;
}

float brdfPdf(const Surface& s, glm::vec3 v, glm::vec3 l, float ps) {
    return gltf::pdf(s.material, s.normal, v, l, ps);
}

glm::vec3 sampleBrdf(const Surface& s, glm::vec3 v, float ps, Rng& rng) {
    float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
    return gltf::sample(s.material, s.normal, v, ps, u0, u1, u2);
}

float powerHeuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

bool finite(glm::vec3 c) {
    return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z);
}

}  // namespace

SkySampler::SkySampler(const scene::LatLong& sky) : mSky(sky) {
    const int w = sky.width, h = sky.height;
    mWeight.resize(std::size_t(w) * h);
    mColCdf.assign(std::size_t(h) * (w + 1), 0.0);
    mRowCdf.assign(std::size_t(h) + 1, 0.0);
    for (int y = 0; y < h; ++y) {
        float sinT = std::sin(kPi * (y + 0.5f) / h);
        double* cdf = &mColCdf[std::size_t(y) * (w + 1)];
        for (int x = 0; x < w; ++x) {
            float wgt = std::max(luminance(sky.texels[std::size_t(y) * w + x]), 0.0f) * sinT;
            mWeight[std::size_t(y) * w + x] = wgt;
            cdf[x + 1] = cdf[x] + wgt;
        }
        mRowCdf[y + 1] = mRowCdf[y] + cdf[w];
    }
    mTotal = mRowCdf[h];
}

glm::vec3 SkySampler::radiance(glm::vec3 dir) const {
    glm::vec2 uv = scene::dirToLatLongUv(dir);
    int x = std::clamp(int(uv.x * mSky.width), 0, mSky.width - 1);
    int y = std::clamp(int(uv.y * mSky.height), 0, mSky.height - 1);
    return mSky.texels[std::size_t(y) * mSky.width + x];
}

float SkySampler::pdf(glm::vec3 dir) const {
    if (black()) return 0.0f;
    glm::vec2 uv = scene::dirToLatLongUv(dir);
    int x = std::clamp(int(uv.x * mSky.width), 0, mSky.width - 1);
    int y = std::clamp(int(uv.y * mSky.height), 0, mSky.height - 1);
    float sinT = std::sqrt(std::max(0.0f, 1.0f - dir.y * dir.y));
    if (sinT <= 1e-6f) return 0.0f;
    // p(texel) / (solid angle per unit uv): d(omega) = 2 pi^2 sin(theta) du dv.
    double p = mWeight[std::size_t(y) * mSky.width + x] / mTotal * mSky.width * mSky.height;
    return float(p / (2.0 * kPi * kPi * sinT));
}

glm::vec3 SkySampler::sample(float u1, float u2, float& pdfOut) const {
    pdfOut = 0.0f;
    if (black()) return glm::vec3(0, 1, 0);
    const int w = mSky.width, h = mSky.height;
    auto pick = [](const double* cdf, int n, double target, float& frac) {
        int i = int(std::upper_bound(cdf, cdf + n + 1, target) - cdf) - 1;
        i = std::clamp(i, 0, n - 1);
        while (i < n - 1 && cdf[i + 1] <= cdf[i]) ++i;  // skip empty cells
        double span = cdf[i + 1] - cdf[i];
        frac = span > 0 ? float(std::clamp((target - cdf[i]) / span, 0.0, 0.999999)) : 0.5f;
        return i;
    };
    float fy, fx;
    int y = pick(mRowCdf.data(), h, u1 * mTotal, fy);
    const double* col = &mColCdf[std::size_t(y) * (w + 1)];
    int x = pick(col, w, u2 * col[w], fx);
    glm::vec3 dir = scene::latLongUvToDir({(x + fx) / w, (y + fy) / h});
    pdfOut = pdf(dir);
    return dir;
}

// The triangles a render traces: the scene's own, or the scene with its height fields displaced
// (Relief.h). Materials and images are always the scene's.
struct Geometry {
    const scene::Scene& scene;
    const RayScene& rays;
    std::vector<int> triangleMaterial;
    const std::vector<std::uint8_t>* displaced;  // per triangle, 1 = a displaced micro-triangle

    Geometry(const scene::Scene& s, const RayScene& r, const std::vector<std::uint8_t>* d)
        : scene(s), rays(r), displaced(d) {
        triangleMaterial.assign(s.indices.size() / 3, 0);
        for (const auto& m : s.meshes)
            for (std::uint32_t t = m.firstIndex / 3; t < (m.firstIndex + m.indexCount) / 3; ++t)
                triangleMaterial[t] = m.material;
    }
    bool isDisplaced(std::uint32_t triangle) const {
        return displaced && (*displaced)[triangle] != 0;
    }
};

// The scene with its height fields as geometry, for one depth.
struct DisplacedScene {
    float depthUv;
    ReliefScene mesh;
    RayScene rays;
    Geometry geometry;
    DisplacedScene(const scene::Scene& s, float depth, int threads)
        : depthUv(depth),
          mesh(displaceHeightFields(s, depth)),
          rays(mesh.scene, threads, BvhBuild::Fast),
          geometry(mesh.scene, rays, &mesh.displaced) {}
};

namespace {
// The camera ray through film point (px, py) of a w x h frame, in pixels from its bottom-left
// as NDC has it (FrameImage rows run top-down: row y is h - 1 - y here): origin on the near
// plane, unit direction.
std::pair<glm::vec3, glm::vec3> cameraRay(const gpu::FrameUniforms& u, float px, float py, int w,
                                          int h) {
    const glm::vec2 ndc(px / w * 2.0f - 1.0f, py / h * 2.0f - 1.0f);
    const glm::vec4 nearP = u.invViewProj * glm::vec4(ndc, -1.0f, 1.0f);
    const glm::vec4 farP = u.invViewProj * glm::vec4(ndc, 1.0f, 1.0f);
    const glm::vec3 a = glm::vec3(nearP) / nearP.w, b = glm::vec3(farP) / farP.w;
    return {a, glm::normalize(b - a)};
}
}  // namespace

struct PathTracer::Impl {
    const scene::Scene& scene;
    const scene::LatLong& sky;
    Geometry flat;
    SkySampler skySampler;
    std::vector<Texture> textures;
    const bool heightFields;
    mutable std::mutex reliefMutex;
    mutable std::shared_ptr<const DisplacedScene> relief;  // the last depth asked for

    Impl(const scene::Scene& s, const RayScene& r, const scene::LatLong& env)
        : scene(s),
          sky(env),
          flat(s, r, nullptr),
          skySampler(env),
          heightFields(hasHeightFields(s)) {
        // Cut-outs and blending would need any-hit filtering; the truth refuses them rather than
        // tracing them as opaque.
        for (const auto& m : s.meshes) {
            const auto& mat = s.materials[std::size_t(std::max(m.material, 0))];
            if (mat.alphaMode != scene::AlphaMode::Opaque)
                throw std::runtime_error("path tracer: material '" + mat.name +
                                         "' is alpha-masked or blended, which the truth does not "
                                         "trace");
        }
        for (const auto& img : s.images) textures.emplace_back(img);
    }

    // The displaced scene a frame traces, or null for the flat one: with relief mapping on, the
    // height fields are geometry (the truth of what the renderer's relief mapping draws); off,
    // the renderer draws them flat and so does the truth. A render holds what it traces.
    std::shared_ptr<const DisplacedScene> displacedFor(const gpu::FrameUniforms& u,
                                                       int threads) const {
        if (!heightFields || !(u.parallaxOn > 0.5f) || !(u.parallaxScale > 0.0f)) return nullptr;
        std::lock_guard lock(reliefMutex);
        if (!relief || relief->depthUv != u.parallaxScale) {
            relief.reset();  // at most one micro-mesh held here
            relief = std::make_shared<const DisplacedScene>(scene, u.parallaxScale, threads);
        }
        return relief;
    }

    const Texture* texture(int index) const {
        return index >= 0 && index < int(textures.size()) ? &textures[index] : nullptr;
    }

    // The material model at a hit: glTF 2.0 metallic-roughness (base colour factor x texture x
    // COLOR_0, metallic and perceptual roughness factors x texture B and G, alpha = roughness^2,
    // normal texture with its scale, emissive, KHR_texture_transform per texture) and Bodhi's
    // extras (uv scale, height map: cavity roughness, and with relief mapping on the displaced
    // surface itself, Relief.h; the extras' roughness is the GGX alpha itself).
    Surface surface(const Geometry& g, const RayScene::Hit& hit, glm::vec3 dir) const {
        const std::uint32_t* idx = &g.scene.indices[std::size_t(hit.triangle) * 3];
        const scene::Vertex &a = g.scene.vertices[idx[0]], &b = g.scene.vertices[idx[1]],
                            &c = g.scene.vertices[idx[2]];
        float w0 = 1.0f - hit.u - hit.v;
        Surface s;
        s.position = a.position * w0 + b.position * hit.u + c.position * hit.v;
        glm::vec3 ng = glm::cross(b.position - a.position, c.position - a.position);
        float ngLen = glm::length(ng);
        ng = ngLen > 0.0f ? ng / ngLen : -dir;
        s.geomNormal = glm::dot(ng, dir) < 0.0f ? ng : -ng;
        glm::vec3 n = glm::normalize(a.normal * w0 + b.normal * hit.u + c.normal * hit.v);
        if (!(glm::dot(n, n) > 0.5f)) n = s.geomNormal;
        // The side of the surface is the side the ray arrives on, by the geometry, not by the
        // triangle's winding: a triangle wound against its vertex normals is still seen from
        // the side its normals give, and a back face seen (a double-sided plane from below)
        // shades with its normals turned to the eye.
        const bool flip = glm::dot(n, s.geomNormal) < 0.0f;
        glm::vec4 tan4 = a.tangent * w0 + b.tangent * hit.u + c.tangent * hit.v;
        glm::vec3 t = glm::vec3(tan4) - n * glm::dot(n, glm::vec3(tan4));
        t = glm::dot(t, t) > 1e-12f ? glm::normalize(t) : glm::vec3(1, 0, 0);
        glm::vec3 bt = glm::cross(n, t) * (tan4.w < 0.0f ? -1.0f : 1.0f);
        const int mi = g.triangleMaterial[hit.triangle];
        const scene::Material& m = scene.materials[std::size_t(std::max(mi, 0))];
        glm::vec2 uv = (a.uv * w0 + b.uv * hit.u + c.uv * hit.v) * m.uvScale;
        // On a displaced micro-triangle uv is the point's own on the undisplaced surface, and
        // its normal the displaced surface's.
        const bool displaced = g.isDisplaced(hit.triangle);
        float height = 1.0f;
        if (const Texture* ht = texture(m.heightImage)) height = ht->sample(uv).r;
        auto uvOf = [&](const scene::UvTransform& tr) {
            return tr.identity() ? uv : glm::vec2(tr.matrix() * glm::vec3(uv, 1.0f));
        };
        glm::vec3 base = glm::vec3(m.baseColor);
        if (const Texture* tx = texture(m.albedoImage))
            base *= glm::vec3(tx->sample(uvOf(m.albedoUv)));
        if (!g.scene.colors.empty())
            base *= glm::vec3(g.scene.colors[idx[0]] * w0 + g.scene.colors[idx[1]] * hit.u +
                              g.scene.colors[idx[2]] * hit.v);
        glm::vec3 nw = n;
        // Where the height field is geometry its slopes are in the normal already; Bodhi's
        // normal maps are derived from the same height map (tools/make_default_scene.cpp), so
        // the normal texture would count them twice.
        if (const Texture* tx = displaced ? nullptr : texture(m.normalImage)) {
            glm::vec3 tn = glm::vec3(tx->sample(uvOf(m.normalUv))) * 2.0f - 1.0f;
            tn.x *= m.normalScale;
            tn.y *= m.normalScale;
            nw = glm::normalize(t * tn.x + bt * tn.y + n * tn.z);
        }
        if (flip) nw = -nw;
        // A shading normal facing away from the eye (interpolated normals at a silhouette, a
        // normal map at grazing view) is turned to just above the view horizon, the convention
        // the renderer draws by: below it the BRDF is 0 and the pixel would be black.
        const glm::vec3 v = -dir;
        const float nv = glm::dot(nw, v);
        constexpr float kMinCos = 0.02f;
        if (nv < kMinCos) nw = glm::normalize(nw + v * (kMinCos - nv));
        s.normal = nw;
        float rough = m.roughness, metallic = m.metallic;
        if (const Texture* tx = texture(m.metallicRoughnessImage)) {
            glm::vec4 mr = tx->sample(uvOf(m.metallicRoughnessUv));
            rough *= mr.g;
            metallic *= mr.b;
        }
        float alpha = m.perceptualRoughness ? rough * rough : rough;
        alpha += m.heightToRoughness * (1.0f - height);
        s.material.baseColor = glm::clamp(base, 0.0f, 1.0f);
        s.material.metallic = std::clamp(metallic, 0.0f, 1.0f);
        s.material.alpha = std::clamp(alpha, gltf::kMinAlpha, 1.0f);
        s.material.dielectricF0 = m.f0;
        s.emissive = m.emissive;
        if (const Texture* tx = texture(m.emissiveImage))
            s.emissive *= glm::vec3(tx->sample(uvOf(m.emissiveUv)));
        return s;
    }

    // Offsets along the geometric normal to the side the new ray leaves from, scaled with the
    // distance from the origin (float spacing grows with magnitude).
    static glm::vec3 offsetOrigin(const Surface& s, glm::vec3 dir) {
        float eps = 1e-4f * (1.0f + glm::length(s.position));
        return s.position + s.geomNormal * (glm::dot(dir, s.geomNormal) >= 0.0f ? eps : -eps);
    }

    // The point lights in range, each with a shadow ray to its position.
    glm::vec3 pointLights(const Geometry& g, const Surface& s, glm::vec3 v,
                          const render::FrameSetup& fs, bool specular) const {
        glm::vec3 sum(0.0f);
        for (const auto& L : fs.lights) {
            glm::vec3 d = glm::vec3(L.positionRadius) - s.position;
            float dist = glm::length(d);
            if (dist >= L.positionRadius.w || dist <= 0.0f) continue;
            glm::vec3 l = d / dist;
            glm::vec3 f = brdfCos(s, v, l, specular);
            if (luminance(f) <= 0.0f) continue;
            glm::vec3 o = offsetOrigin(s, l);
            float reach = glm::length(glm::vec3(L.positionRadius) - o) * 0.9999f;
            if (!g.rays.occluded(o, l, reach))
                sum += f * glm::vec3(L.color) *
                       gpu::pointLightFalloff(dist / L.color.w, L.positionRadius.w / L.color.w);
        }
        return sum;
    }

    // Sun, point lights and one sky sample (MIS-weighted against BRDF sampling).
    glm::vec3 direct(const Geometry& g, const Surface& s, glm::vec3 v, const render::FrameSetup& fs,
                     float ps, bool specular, Rng& rng) const {
        const RayScene& rays = g.rays;
        const auto& u = fs.uniforms;
        glm::vec3 sum(0.0f);
        glm::vec3 sunDir(u.sunDir), sunRad(u.sunRadiance);
        if (luminance(sunRad) > 0.0f) {
            glm::vec3 f = brdfCos(s, v, sunDir, specular);
            if (luminance(f) > 0.0f && !rays.occluded(offsetOrigin(s, sunDir), sunDir, kInf))
                sum += f * sunRad;
        }
        sum += pointLights(g, s, v, fs, specular);
        float pdfL;
        glm::vec3 l = skySampler.sample(rng.uniform(), rng.uniform(), pdfL);
        if (pdfL > 0.0f) {
            glm::vec3 f = brdfCos(s, v, l, specular);
            if (luminance(f) > 0.0f && !rays.occluded(offsetOrigin(s, l), l, kInf)) {
                float w = powerHeuristic(pdfL, brdfPdf(s, v, l, ps));
                sum += f * skySampler.radiance(l) * u.skyIntensity * (w / pdfL);
            }
        }
        return sum;
    }

    // The specular part of the BRDF times N.L (brdfCos's horizon rule, without the diffuse).
    static glm::vec3 specularCos(const Surface& s, glm::vec3 v, glm::vec3 l) {
        if (glm::dot(s.geomNormal, l) <= 0.0f) return glm::vec3(0.0f);
        glm::vec3 d, sp;
        gltf::evaluateParts(s.material, s.normal, v, l, d, sp);
        return sp;
    }

    // The sky reflected by the specular lobe at `s`, from `pairs` pairs of one GGX lobe sample and
    // one sky sample (power heuristic): the mean of all pairs, and in `half` the even and odd
    // pairs' means apart.
    glm::dvec3 reflection(const Geometry& g, const Surface& s, glm::vec3 v, float skyIntensity,
                          int pairs, Rng& rng, glm::dvec3 half[2]) const {
        half[0] = half[1] = glm::dvec3(0.0);
        if (skySampler.black()) return glm::dvec3(0.0);
        const RayScene& rays = g.rays;
        for (int k = 0; k < pairs; ++k) {
            glm::vec3 c(0.0f);
            const glm::vec3 lb =
                gltf::sample(s.material, s.normal, v, 1.0f, 0.0f, rng.uniform(), rng.uniform());
            const float pb = gltf::pdf(s.material, s.normal, v, lb, 1.0f);
            if (pb > 0.0f) {
                const glm::vec3 f = specularCos(s, v, lb);
                if (luminance(f) > 0.0f && !rays.occluded(offsetOrigin(s, lb), lb, kInf))
                    c +=
                        f * skySampler.radiance(lb) * (powerHeuristic(pb, skySampler.pdf(lb)) / pb);
            }
            float ps;
            const glm::vec3 ls = skySampler.sample(rng.uniform(), rng.uniform(), ps);
            if (ps > 0.0f) {
                const glm::vec3 f = specularCos(s, v, ls);
                if (luminance(f) > 0.0f && !rays.occluded(offsetOrigin(s, ls), ls, kInf))
                    c += f * skySampler.radiance(ls) *
                         (powerHeuristic(ps, gltf::pdf(s.material, s.normal, v, ls, 1.0f)) / ps);
            }
            if (finite(c)) half[k & 1] += glm::dvec3(c * skyIntensity);
        }
        const glm::dvec3 all = (half[0] + half[1]) / double(pairs);
        const int even = (pairs + 1) / 2, odd = pairs / 2;
        half[0] /= double(even);
        half[1] = odd > 0 ? half[1] / double(odd) : half[0];
        return all;
    }

    glm::vec3 tracePath(const Geometry& g, glm::vec3 origin, glm::vec3 dir,
                        const render::FrameSetup& fs, const PathOptions& o, Rng& rng) const {
        const auto& u = fs.uniforms;
        const RayScene& rays = g.rays;
        RayScene::Hit hit;
        if (!rays.intersect(origin, dir, kInf, hit)) return sky.sample(dir) * u.skyIntensity;
        glm::vec3 radiance(0.0f), beta(1.0f);
        for (int depth = 0; depth < o.bounces; ++depth) {
            Surface s = surface(g, hit, dir);
            glm::vec3 v = -dir;
            radiance += beta * s.emissive;
            float ps = specularProbability(s, v, o.specular);
            radiance += beta * direct(g, s, v, fs, ps, o.specular, rng);
            // One BRDF sample: it carries the sky's MIS partner and, if bounces remain, the path.
            glm::vec3 l = sampleBrdf(s, v, ps, rng);
            float pdf = brdfPdf(s, v, l, ps);
            if (!(pdf > 0.0f)) break;
            glm::vec3 f = brdfCos(s, v, l, o.specular);
            if (luminance(f) <= 0.0f) break;
            glm::vec3 next = beta * f / pdf;
            glm::vec3 o2 = offsetOrigin(s, l);
            if (!rays.intersect(o2, l, kInf, hit)) {
                float w = powerHeuristic(pdf, skySampler.pdf(l));
                radiance += next * skySampler.radiance(l) * u.skyIntensity * w;
                break;
            }
            beta = next;
            dir = l;
        }
        return radiance;
    }
};

PathTracer::PathTracer(const scene::Scene& scene, const RayScene& rays, const scene::LatLong& sky)
    : mImpl(std::make_unique<Impl>(scene, rays, sky)) {}
PathTracer::~PathTracer() = default;

PathImage PathTracer::render(const render::FrameSetup& fs, const PathOptions& o) const {
    auto t0 = std::chrono::steady_clock::now();
    const auto& u = fs.uniforms;
    const int w = int(u.viewport.x), h = int(u.viewport.y);
    PathImage out;
    out.radiance = Image(w, h, 3, 0.0f);
    out.evenHalf = Image(w, h, 3, 0.0f);
    out.oddHalf = Image(w, h, 3, 0.0f);
    const int spp = std::max(o.samplesPerPixel, 1);
    const std::shared_ptr<const DisplacedScene> displaced = mImpl->displacedFor(u, o.threads);
    const Geometry& g = displaced ? displaced->geometry : mImpl->flat;
    if (displaced) out.relief = displaced->mesh.stats;
    std::atomic<std::size_t> dropped{0};
    parallelFor(h, o.threads, o.progress ? "path tracing" : "", [&](int y) {
        for (int x = 0; x < w; ++x) {
            std::size_t i = std::size_t(y) * w + x;
            Rng rng(o.seed * 0x9E3779B97F4A7C15ull + i * 0x100000001B3ull + 1);
            glm::dvec3 sum[2] = {glm::dvec3(0.0), glm::dvec3(0.0)};
            int count[2] = {0, 0};
            const int glRow = h - 1 - y;
            for (int k = 0; k < spp; ++k) {
                const float jy = rng.uniform(), jx = rng.uniform();
                const auto [a, dir] = cameraRay(u, x + jx, glRow + jy, w, h);
                glm::vec3 c = mImpl->tracePath(g, a, dir, fs, o, rng);
                if (!finite(c)) {
                    dropped.fetch_add(1);
                    continue;
                }
                sum[k & 1] += glm::dvec3(glm::min(c, glm::vec3(gpu::kHalfMax)));
                ++count[k & 1];
            }
            for (int ch = 0; ch < 3; ++ch) {
                double e = count[0] ? sum[0][ch] / count[0] : 0.0;
                double d = count[1] ? sum[1][ch] / count[1] : e;
                int n = count[0] + count[1];
                out.radiance.data[i * 3 + ch] = n ? float((sum[0][ch] + sum[1][ch]) / n) : 0.0f;
                out.evenHalf.data[i * 3 + ch] = float(e);
                out.oddHalf.data[i * 3 + ch] = float(d);
            }
        }
    });
    out.droppedSamples = dropped.load();
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

TermTruths PathTracer::terms(const render::FrameSetup& fs, const TermOptions& o) const {
    const auto t0 = std::chrono::steady_clock::now();
    const auto& u = fs.uniforms;
    const int w = int(u.viewport.x), h = int(u.viewport.y);
    TermTruths out;
    const auto black = [&] { return Image(w, h, 3, 0.0f); };
    out.specular = black();
    out.reflection = black();
    out.reflectionEven = black();
    out.reflectionOdd = black();
    out.pointLights = black();
    out.hit.assign(std::size_t(w) * h, 0);
    const std::shared_ptr<const DisplacedScene> displaced = mImpl->displacedFor(u, o.threads);
    const Geometry& g = displaced ? displaced->geometry : mImpl->flat;
    const int pairs = std::max(2, o.skyRays / 2);
    const glm::vec3 sunDir(u.sunDir), sunRad(u.sunRadiance);
    parallelFor(h, o.threads, "", [&](int y) {
        for (int x = 0; x < w; ++x) {
            const std::size_t i = std::size_t(y) * w + x;
            Rng rng(o.seed * 0x9E3779B97F4A7C15ull + i * 0x100000001B3ull + 1);
            const auto [a, dir] = cameraRay(u, x + 0.5f, h - 1 - y + 0.5f, w, h);
            RayScene::Hit hit;
            if (!g.rays.intersect(a, dir, kInf, hit)) continue;
            out.hit[i] = 1;
            const Surface s = mImpl->surface(g, hit, dir);
            const glm::vec3 v = -dir;
            glm::vec3 spec(0.0f);
            if (luminance(sunRad) > 0.0f) {
                const glm::vec3 f = Impl::specularCos(s, v, sunDir);
                if (luminance(f) > 0.0f &&
                    !g.rays.occluded(Impl::offsetOrigin(s, sunDir), sunDir, kInf))
                    spec = glm::min(f * sunRad, glm::vec3(gpu::kHalfMax));
            }
            const glm::vec3 lights =
                glm::min(mImpl->pointLights(g, s, v, fs, true), glm::vec3(gpu::kHalfMax));
            glm::dvec3 half[2];
            const glm::dvec3 all = mImpl->reflection(g, s, v, u.skyIntensity, pairs, rng, half);
            for (int c = 0; c < 3; ++c) {
                out.specular.data[i * 3 + c] = spec[c];
                out.pointLights.data[i * 3 + c] = lights[c];
                out.reflection.data[i * 3 + c] = float(all[c]);
                out.reflectionEven.data[i * 3 + c] = float(half[0][c]);
                out.reflectionOdd.data[i * 3 + c] = float(half[1][c]);
            }
        }
    });
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

Image displayImage(const Image& radiance, float exposure) {
    Image out(radiance.width, radiance.height, 3, 0.0f);
    for (std::size_t p = 0; p < radiance.pixels(); ++p) {
        const float* c = &radiance.data[p * radiance.channels];
        glm::vec3 g = gpu::toneMapGrade(glm::vec3(c[0], c[1], c[2]), exposure);
        for (int ch = 0; ch < 3; ++ch)
            out.data[p * 3 + ch] = std::round(gpu::linearToSrgb(g[ch]) * 255.0f) / 255.0f;
    }
    return out;
}

ConvergedEstimate extrapolateConverged(const std::vector<std::pair<int, double>>& at) {
    ConvergedEstimate e;
    const std::size_t k = at.size();
    if (k == 0) return e;
    e.value = at.back().second;
    e.method = "the last point, " + std::to_string(at.back().first);
    if (k < 2) return e;
    const auto [n2, s2] = at[k - 2];
    const auto [n3, s3] = at[k - 1];
    if (n3 != n2) {
        e.value = (double(n3) * s3 - double(n2) * s2) / double(n3 - n2);
        e.method = "a - b/n from " + std::to_string(n2) + " and " + std::to_string(n3);
    }
    if (k >= 3) {
        const auto [n1, s1] = at[k - 3];
        const double d1 = s2 - s1, d2 = s3 - s2, r = d1 != 0.0 ? d2 / d1 : 0.0;
        if (std::int64_t(n2) * n2 == std::int64_t(n1) * n3 && r > 0.0 && r < 0.95) {
            e.value = s3 + d2 * r / (1.0 - r);
            e.method = "geometric gains from " + std::to_string(n1) + ", " + std::to_string(n2) +
                       " and " + std::to_string(n3);
        }
    }
    return e;
}

double halfPsnr(const PathImage& image, float exposure) {
    return psnr(displayImage(image.evenHalf, exposure), displayImage(image.oddHalf, exposure), 1.0);
}

}  // namespace bodhi::accuracy
