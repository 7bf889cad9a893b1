#include "accuracy/Evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "accuracy/PathTracer.h"
#include "renderer/FrameSetup.h"

namespace bodhi::accuracy {
using core::Stage;
namespace {
// Misclassification is counted where the sun visibly lights the surface: below this N.L its
// direct light is under a tenth of full and a wrong lit/dark call does not show (and at the
// terminator the ray-traced mesh shadows itself where smooth shading says "lit").
constexpr float kLitNdotL = 0.1f;
}  // namespace

std::vector<Stage> evaluationStages() {
    return {Stage::Depth,    Stage::Normals,    Stage::Shadow, Stage::Diffuse,
            Stage::Specular, Stage::Reflection, Stage::Ssao,   Stage::Final};
}

core::Quality topQuality(const core::Quality& base) {
    core::Quality q = base;
    q.shadowMapSize = 4096;
    q.poissonTaps = 32;
    q.ssaoSamples = 64;
    q.ssaoBlurTaps = 16;
    return q;
}

std::string defaultScenePath(const std::string& assetDir) {
    return assetDir + "/default.glb";
}

std::string skyPath(const std::string& assetDir, const std::string& sky) {
    // Mirrors the renderer: "default" is RendererOptions::defaultSky.
    return assetDir + "/skies/" + (sky == "default" ? render::RendererOptions{}.defaultSky : sky) +
           ".exr";
}

std::string finalReferenceName(const ReferenceOptions& o) {
    return o.finalTruthSpp > 0
               ? "path-traced direct truth (" + std::to_string(o.finalTruthSpp) + " spp)"
               : std::string("top-quality frame");
}

double relativeMae(const Image& frame, const Image& truth, const Mask& scored) {
    double num = 0, den = 0;
    const int ch = truth.channels;
    for (std::size_t p = 0; p < truth.pixels(); ++p) {
        if (!scored[p]) continue;
        for (int c = 0; c < ch; ++c) {
            const std::size_t k = p * ch + c;
            num += std::abs(double(frame.data[k]) - truth.data[k]);
            den += std::abs(double(truth.data[k]));
        }
    }
    return den > 0 ? num / den : std::nan("");
}

double meanRatio(const Image& frame, const Image& truth, const Mask& scored) {
    double a = 0, b = 0;
    const int ch = truth.channels;
    for (std::size_t p = 0; p < truth.pixels(); ++p)
        if (scored[p])
            for (int c = 0; c < ch; ++c) {
                a += frame.data[p * ch + c];
                b += truth.data[p * ch + c];
            }
    return b > 0 ? a / b : std::nan("");
}

Image finalRgb(const core::FrameImage& frame) {
    for (const auto& s : frame.stages)
        if (s.stage == Stage::Final) return rgb8ToImage(s.rgba8, s.width, s.height);
    throw std::runtime_error("frame has no final stage");
}

Evaluator::Evaluator(render::Renderer& renderer, const SceneCase& sc, const std::string& assetDir,
                     const ReferenceOptions& options)
    : mRenderer(renderer), mCase(sc), mOptions(options) {
    std::string scenePath = sc.scenePath.empty() ? defaultScenePath(assetDir) : sc.scenePath;
    mScene = scene::loadGltf(scenePath);
    mSky = scene::loadLatLongExr(skyPath(assetDir, sc.desc.sky));
    const scene::Scene& cpu = mScene;
    const scene::LatLong& env = mSky;
    mSh = scene::projectIrradianceSH(env);
    mIrradianceMap = scene::projectIrradianceMap(env);
    // The truths are traced at the asked size through pixel centres (the path tracer samples
    // the pixel's area itself), from a G-buffer rendered without supersampling: a supersampled
    // frame's G-buffer stages come back box-filtered (averaged depths and normals) and its setup
    // has the k-times viewport.
    core::FrameDesc base = sc.desc;
    base.quality.supersample = 1;
    // The same matrices the renderer builds for this desc (shadow-map size does not enter them).
    mSetup = render::makeFrameSetup(base, cpu.bounds, scene::focusBounds(cpu), mSh,
                                    float(sc.desc.quality.shadowMapSize));
    const render::FrameSetup& setup = mSetup;
    std::fprintf(stderr, "reference '%s': %zu triangles, sky %dx%d\n", sc.name.c_str(),
                 cpu.triangleCount(), env.width, env.height);
    // Each step says when it starts: the renders and the ray scene take seconds on llvmpipe.
    const auto t0 = std::chrono::steady_clock::now();
    const auto step = [&](const char* what) {
        std::fprintf(stderr, "  [%.1f s] %s\n",
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                     what);
    };
    // The AO truth's radius is the renderer's: quality.ssao_radius in units of the scene's scale.
    mAoScale = sc.desc.quality.ssaoRadius > 0.0f
                   ? setup.uniforms.ssaoRadius / sc.desc.quality.ssaoRadius
                   : 1.0f;
    mOptions.aoRadius = sc.desc.quality.ssaoRadius * mAoScale;
    step("building the ray scene");
    mRays = std::make_unique<RayScene>(cpu, options.threads);
    step("rendering the G-buffer to trace from");
    mGBuffer = renderGBuffer(base, setup);
    step("tabulating the sky's irradiance");
    IrradianceTable table(env);
    step("tracing the reference");
    mReference = traceReference(*mRays, mGBuffer, glm::vec3(setup.uniforms.sunDir), mOptions);
    mReference.irradiance = Image(mGBuffer.width, mGBuffer.height, 3, 0.0f);
    for (std::size_t i = 0; i < mReference.irradiance.pixels(); ++i)
        if (mGBuffer.geometry[i]) {
            const glm::vec3 e = table(mGBuffer.normal[i]);
            for (int c = 0; c < 3; ++c) mReference.irradiance.data[i * 3 + c] = e[c];
        }
    mReference.irradianceMaxRelError = table.maxRelativeError();
    mReference.irradianceMeanRelError = table.meanRelativeError();
    mAoByRadius[sc.desc.quality.ssaoRadius] = mReference.ao;
    const SkySampler skySampler(env);
    traceSkyLight(*mRays, mGBuffer, skySampler, mOptions, mReference);
    step("tracing the specular, reflection and point-light truths");
    traceTermTruths(cpu, env, options);
    {
        step("rendering the diffuse without sky occlusion (the albedo the truth is lit with)");
        core::FrameDesc open = base;
        open.quality.skyOcclusion = false;
        mDiffuseOpen = renderStage(open, Stage::Diffuse, 3);
    }
    mSunWeight = Image(mGBuffer.width, mGBuffer.height, 1, 0.0f);
    glm::vec3 sun(setup.uniforms.sunDir);
    for (std::size_t i = 0; i < mSunWeight.pixels(); ++i)
        if (mGBuffer.geometry[i])
            mSunWeight.data[i] = std::max(0.0f, glm::dot(mGBuffer.normal[i], sun));
    mSunLit.resize(mSunWeight.pixels());
    for (std::size_t i = 0; i < mSunLit.size(); ++i) mSunLit[i] = mSunWeight.data[i] > kLitNdotL;
    if (options.finalTruthSpp > 0) {
        step("path-tracing the direct-lighting truth to score the final against");
        if (!mTracer) throw std::runtime_error(mTracerRefusal);
        PathOptions p;
        p.samplesPerPixel = options.finalTruthSpp;
        p.bounces = 1;
        p.threads = options.threads;
        p.progress = options.progress;
        const PathImage truth = mTracer->render(setup, p);
        mReferenceFinal = displayImage(truth.radiance, sc.desc.exposure);
    } else {
        core::FrameDesc top = sc.desc;
        top.quality = topQuality(sc.desc.quality);
        step("rendering the top-quality final to score against");
        mReferenceFinal = finalRgb(render(top));
    }
    step("reference ready");
}

Evaluator::~Evaluator() = default;

void Evaluator::traceTermTruths(const scene::Scene& cpu, const scene::LatLong& env,
                                const ReferenceOptions& options) {
    try {
        mTracer = std::make_unique<PathTracer>(cpu, *mRays, env);
    } catch (const std::runtime_error& refused) {
        // A scene the path tracer refuses (alpha cut-outs) keeps its other truths; these
        // three figures are then NaN.
        mTracerRefusal = refused.what();
        std::fprintf(stderr, "  %s: specular, reflection and point lights not scored\n",
                     refused.what());
        return;
    }
    TermOptions to;
    to.skyRays = options.skyRays;
    to.threads = options.threads;
    mTerms = mTracer->terms(mSetup, to);
    mTermScored = mTerms.hit;
    for (std::size_t i = 0; i < mTermScored.size(); ++i) mTermScored[i] &= mGBuffer.geometry[i];
    double diff = 0, sum = 0;
    for (std::size_t k = 0; k < mTerms.reflection.data.size(); ++k)
        if (mTermScored[k / 3]) {
            diff += std::abs(double(mTerms.reflectionEven.data[k]) - mTerms.reflectionOdd.data[k]);
            sum += std::abs(double(mTerms.reflection.data[k]));
        }
    mReflectionNoise = sum > 0 ? 0.5 * diff / sum : 0.0;
}

std::size_t Evaluator::termTruthPixels() const {
    return std::size_t(std::count(mTermScored.begin(), mTermScored.end(), 1));
}

Image Evaluator::renderStage(core::FrameDesc desc, Stage stage, int channels) const {
    desc.stages = {stage};
    desc.format = core::ImageFormat::Exr;
    const core::FrameImage f = mRenderer.render(desc);
    if (!f.ok()) throw std::runtime_error("render failed: " + f.error);
    return stageImage(f, stage, channels);
}

const PathTracer& Evaluator::tracer() const {
    if (!mTracer) throw std::runtime_error(mTracerRefusal);
    return *mTracer;
}

GBuffer Evaluator::renderGBuffer(core::FrameDesc desc, const render::FrameSetup& setup) const {
    desc.stages = {Stage::Depth, Stage::Normals};  // all the rays start from
    desc.format = core::ImageFormat::Exr;
    const core::FrameImage frame = mRenderer.render(desc);
    if (!frame.ok()) throw std::runtime_error("render failed: " + frame.error);
    return gbufferFromFrame(frame, setup.uniforms.invViewProj);
}

namespace {
// The camera `c` turned by `deg` about the vertical through its target.
core::Camera orbited(core::Camera c, double deg) {
    const double a = deg * 3.14159265358979323846 / 180.0;
    const double dx = c.eye[0] - c.target[0], dz = c.eye[2] - c.target[2];
    c.eye[0] = float(c.target[0] + dx * std::cos(a) - dz * std::sin(a));
    c.eye[2] = float(c.target[2] + dx * std::sin(a) + dz * std::cos(a));
    return c;
}
}  // namespace

void Evaluator::runUpTemporalHistory(core::FrameDesc& desc, int frames, double degPerS) const {
    const core::Camera end = desc.camera ? *desc.camera : mRenderer.framingCamera(desc.scene);
    desc.quality.temporal = core::Temporal::Taa;
    desc.quality.supersample = 1;
    // One history, started afresh by the first frame (so one run-up never continues another's).
    desc.historyId = 1;
    desc.camera = end;
    desc.historyReset = frames <= 1;
    core::FrameDesc d = desc;
    d.stages = {core::Stage::Final};
    d.format = core::ImageFormat::Png;
    const double step = degPerS / 30.0;
    for (int i = 0; i + 1 < frames; ++i) {
        d.camera = orbited(end, -step * double(frames - 1 - i));
        d.historyReset = i == 0;
        const core::FrameImage f = mRenderer.render(d);
        if (!f.ok()) throw std::runtime_error("temporal frame failed: " + f.error);
    }
}

core::FrameImage Evaluator::render(core::FrameDesc desc) const {
    desc.stages = evaluationStages();
    desc.format = core::ImageFormat::Exr;
    core::FrameImage frame = mRenderer.render(desc);
    if (!frame.ok()) throw std::runtime_error("render failed: " + frame.error);
    return frame;
}

double Evaluator::servedGpuMs(core::FrameDesc desc, int repeats, double warmupMs) const {
    desc.stages = {Stage::Final};
    desc.format = core::ImageFormat::Jpeg;
    desc.timePasses = true;
    mRenderer.setGpuJpeg(true);  // false where there is no GPU encoder: JPEG on the CPU, untimed
    const int n = std::max(repeats, 1);
    auto renderOne = [&] {
        core::FrameImage frame = mRenderer.render(desc);
        if (!frame.ok()) {
            mRenderer.setGpuJpeg(false);
            throw std::runtime_error("render failed: " + frame.error);
        }
        return frame.gpuTotalMs;
    };
    const auto t0 = std::chrono::steady_clock::now();
    const auto warm = std::chrono::duration<double, std::milli>(std::max(warmupMs, 0.0));
    for (int r = 0; r < n || std::chrono::steady_clock::now() - t0 < warm; ++r) renderOne();
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < n; ++r) best = std::min(best, renderOne());
    mRenderer.setGpuJpeg(false);  // the scoring renders read every stage back
    return best;
}

const Image& Evaluator::aoTruth(float radius) const {
    auto it = mAoByRadius.find(radius);
    if (it != mAoByRadius.end()) return it->second;
    ReferenceOptions o = mOptions;
    o.aoRadius = radius * mAoScale;
    return mAoByRadius[radius] = traceAo(*mRays, mGBuffer, o);
}

const Evaluator::AreaTruth& Evaluator::areaTruth(int k, float aoRadius) const {
    const auto key = std::make_pair(k, aoRadius);
    if (auto it = mAreaTruths.find(key); it != mAreaTruths.end()) return it->second;
    // The k-times frame at one sample a pixel: its pixel centres are the sub-pixel positions
    // the supersampled frame shades (the same camera; the aspect ratio is unchanged).
    core::FrameDesc big = mCase.desc;
    big.quality.supersample = 1;
    big.width *= k;
    big.height *= k;
    const render::FrameSetup setup = render::makeFrameSetup(
        big, mScene.bounds, scene::focusBounds(mScene), mSh, float(big.quality.shadowMapSize));
    ReferenceOptions o = mOptions;
    o.aoRadius = aoRadius * mAoScale;
    const Reference fine =
        traceReference(*mRays, renderGBuffer(big, setup), glm::vec3(setup.uniforms.sunDir), o);
    return mAreaTruths[key] = AreaTruth{boxFilter(fine.shadow, k), boxFilter(fine.ao, k)};
}

const Image& Evaluator::shadowTruth(const core::Quality& q) const {
    return q.supersample > 1 ? areaTruth(q.supersample, q.ssaoRadius).shadow : mReference.shadow;
}

const Image& Evaluator::aoTruth(const core::Quality& q) const {
    return q.supersample > 1 ? areaTruth(q.supersample, q.ssaoRadius).ao : aoTruth(q.ssaoRadius);
}

Image Evaluator::diffuseTruth() const {
    // The albedo is the open diffuse over the renderer's unoccluded irradiance (its CPU twin,
    // which the GPU map is; the division undoes the renderer's own multiplication, so the map
    // does not enter the truth); the light is the traced sky past the scene.
    Image out(mGBuffer.width, mGBuffer.height, 3, 0.0f);
    for (std::size_t i = 0; i < out.pixels(); ++i) {
        if (!mGBuffer.geometry[i]) continue;
        const glm::vec3 eMap = mIrradianceMap(mGBuffer.normal[i]);
        for (int c = 0; c < 3; ++c) {
            const std::size_t k = i * 3 + c;
            // Where the sky is black the albedo cannot be recovered; such pixels keep the
            // open diffuse (rare and dark).
            out.data[k] = eMap[c] > 1e-4f
                              ? mDiffuseOpen.data[k] * mReference.skyLight.data[k] / eMap[c]
                              : mDiffuseOpen.data[k];
        }
    }
    return out;
}

void Evaluator::scorePointLights(const core::FrameDesc& desc, TermErrors& e) const {
    const int w = mGBuffer.width, h = mGBuffer.height;
    const core::PointLights& a = desc.pointLights;
    const core::PointLights& b = mCase.desc.pointLights;
    if (!mTracer || desc.width != w || desc.height != h || a.count != b.count ||
        a.intensity != b.intensity || a.radius != b.radius)
        return;
    Image lit = renderStage(desc, Stage::Composite, 3);
    core::FrameDesc dark = desc;
    dark.pointLights.count = 0;
    const Image unlit = renderStage(dark, Stage::Composite, 3);
    if (lit.width != w || lit.height != h) return;
    for (std::size_t k = 0; k < lit.data.size(); ++k) lit.data[k] -= unlit.data[k];
    e.pointLightsMeanRatio = meanRatio(lit, mTerms.pointLights, mTermScored);
    e.pointLightsRelMae = relativeMae(lit, mTerms.pointLights, mTermScored);
}

void Evaluator::scoreFinal(const Image& rgb, TermErrors& e) const {
    Image img = rgb;
    if (img.width != mReferenceFinal.width || img.height != mReferenceFinal.height)
        img = resizeBilinear(img, mReferenceFinal.width, mReferenceFinal.height);
    e.finalPsnr = psnr(mReferenceFinal, img, 1.0);
    e.finalSsim = ssim(mReferenceFinal, img, 1.0);
    e.finalFlip = flip(mReferenceFinal, img);
}

TermErrors Evaluator::score(const core::FrameImage& frame, const core::Quality& quality) const {
    const Image& shadowRef = shadowTruth(quality);
    const int w = mGBuffer.width, h = mGBuffer.height;
    auto fullSize = [&](Image img) {
        return img.width == w && img.height == h ? img : resizeBilinear(img, w, h);
    };
    const Mask& m = mGBuffer.geometry;
    TermErrors e;
    Image shadow = fullSize(stageImage(frame, Stage::Shadow, 1));
    double num = 0, den = 0;
    for (std::size_t p = 0; p < shadow.pixels(); ++p) {
        num += mSunWeight.data[p] * std::abs(double(shadow.data[p]) - shadowRef.data[p]);
        den += mSunWeight.data[p];
    }
    e.shadowMae = den > 0 ? num / den : 0.0;
    ShadowCounts counts = shadowMisclassification(shadowRef, shadow, 0.5f, mSunLit);
    e.shadowLitButDark = counts.litButDarkFraction();
    e.shadowDarkButLit = counts.darkButLitFraction();
    {
        // The same classification over the truly shadowed pixels and over the penumbra band.
        const int r = kPenumbraBandPixels;
        std::size_t shadowed = 0, shadowedWrong = 0, band = 0, bandWrong = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const std::size_t p = std::size_t(y) * w + x;
                if (!mSunLit[p]) continue;
                const bool lit = shadowRef.data[p] >= 0.5f;
                const bool wrong = (shadow.data[p] >= 0.5f) != lit;
                if (!lit) shadowed++, shadowedWrong += wrong;
                bool edge = false;
                for (int dy = -r; dy <= r && !edge; ++dy)
                    for (int dx = -r; dx <= r && !edge; ++dx) {
                        const int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                        const std::size_t q = std::size_t(yy) * w + xx;
                        edge = m[q] && (shadowRef.data[q] >= 0.5f) != lit;
                    }
                if (edge) band++, bandWrong += wrong;
            }
        e.shadowOverShadowed = shadowed ? double(shadowedWrong) / shadowed : 0.0;
        e.shadowOverPenumbra = band ? double(bandWrong) / band : 0.0;
    }
    Image ao = fullSize(stageImage(frame, Stage::Ssao, 1));
    const Image& aoRef = aoTruth(quality);
    e.aoMae = mae(aoRef, ao, m);
    e.aoRmse = rmse(aoRef, ao, m);
    // Diffuse and sky occlusion are scored at the reference's own size (a scaled frame's
    // diffuse is another set of surface points).
    Image diffuse = stageImage(frame, Stage::Diffuse, 3);
    if (diffuse.width == w && diffuse.height == h) {
        const Image truth = diffuseTruth();
        double dn = 0, dd = 0, sn = 0;
        std::size_t sc = 0;
        for (std::size_t p = 0; p < truth.pixels(); ++p) {
            if (!m[p]) continue;
            for (int c = 0; c < 3; ++c) {
                const std::size_t k = p * 3 + c;
                dn += std::abs(double(diffuse.data[k]) - truth.data[k]);
                dd += std::abs(double(truth.data[k]));
                // Where the open diffuse is black the frame's occlusion cannot be read.
                if (mDiffuseOpen.data[k] > 1e-5f) {
                    const double frameOcclusion =
                        std::clamp(double(diffuse.data[k]) / mDiffuseOpen.data[k], 0.0, 1.0);
                    sn += std::abs(frameOcclusion - mReference.skyVisibility.data[k]);
                    ++sc;
                }
            }
        }
        e.diffuseRelMae = dd > 0 ? dn / dd : 0.0;
        e.skyOcclusionMae = sc ? sn / double(sc) : 0.0;
    } else {
        e.diffuseRelMae = std::nan("");
        e.skyOcclusionMae = std::nan("");
    }
    scoreSpecularAndReflection(frame, e);
    scoreFinal(finalRgb(frame), e);
    return e;
}

// Specular and reflection against the tracer's own first hits, over the pixels where both see
// the scene, at the reference's size.
void Evaluator::scoreSpecularAndReflection(const core::FrameImage& frame, TermErrors& e) const {
    const int w = mGBuffer.width, h = mGBuffer.height;
    Image specular = stageImage(frame, Stage::Specular, 3);
    Image reflection = stageImage(frame, Stage::Reflection, 3);
    if (mTracer && specular.width == w && specular.height == h) {
        e.specularRelMae = relativeMae(specular, mTerms.specular, mTermScored);
        e.reflectionRelMae = relativeMae(reflection, mTerms.reflection, mTermScored);
        e.specularMeanRatio = meanRatio(specular, mTerms.specular, mTermScored);
        e.reflectionMeanRatio = meanRatio(reflection, mTerms.reflection, mTermScored);
    } else {
        e.specularRelMae = std::nan("");
        e.reflectionRelMae = std::nan("");
        e.specularMeanRatio = std::nan("");
        e.reflectionMeanRatio = std::nan("");
    }
}

}  // namespace bodhi::accuracy
