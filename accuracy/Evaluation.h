#pragma once
// One scene against its reference: renders the G-buffer once, traces the Embree reference from
// it, renders a top-quality frame (or path-traces the direct-lighting truth, with
// ReferenceOptions::finalTruthSpp) as the reference for `final`, then scores any frame of the
// same scene term by term.
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "accuracy/PathTracer.h"
#include "accuracy/Reference.h"
#include "core/FrameDesc.h"
#include "renderer/FrameSetup.h"
#include "renderer/Renderer.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/Scene.h"

namespace bodhi::accuracy {

/// Error of one frame, per approximated term. Shadow, ssao and diffuse are against the Embree
/// reference over surface pixels; specular and reflection against the path tracer's per-term
/// truths (TermTruths); final is against the renderer's own top-quality frame, or the
/// path-traced truth (ReferenceOptions::finalTruthSpp).
struct TermErrors {
    /// |VSM visibility - ray-traced visibility| weighted by max(0, N.L): the error in the sun's
    /// direct light relative to its mean, so micro self-shadowing at grazing sun (where N.L is
    /// ~0 and nothing shows) does not swamp what the knobs change.
    double shadowMae = 0;
    double shadowLitButDark = 0;  ///< fraction of sun-facing pixels (N.L > 0.1), threshold 0.5
    double shadowDarkButLit = 0;  ///< the same fraction, dark in truth but lit: light bleeding
    /// Misclassified share of the sun-facing pixels that are truly shadowed (the rates above
    /// are over every sun-facing pixel, most of them lit and easy).
    double shadowOverShadowed = 0;
    /// Misclassified share of the sun-facing pixels in the penumbra band: within
    /// kPenumbraBandPixels of a pixel of the other class in the truth.
    double shadowOverPenumbra = 0;
    /// |SSAO (blurred) - ray-traced cosine-weighted visibility within the same radius|; the
    /// default final does not show this stage (sky occlusion replaces it).
    double aoMae = 0;
    double aoRmse = 0;
    /// |the frame's sky occlusion - traced sky visibility| per channel: the frame's is its
    /// diffuse over the same frame's diffuse rendered without sky occlusion.
    double skyOcclusionMae = 0;
    /// sum |diffuse - truth| / sum |truth| over RGB; the truth is the albedo times the traced
    /// sky irradiance past the scene (sky visibility included) over pi.
    double diffuseRelMae = 0;
    /// sum |specular - truth| / sum |truth| over RGB of the pixels where both the frame and the
    /// truth's centre ray see the scene; the truth is the sun's radiance x traced visibility x
    /// the specular part of the glTF BRDF (TermTruths::specular).
    double specularRelMae = 0;
    /// The same for the reflection stage against the sky's radiance x traced visibility over the
    /// glTF BRDF's specular part (TermTruths::reflection).
    double reflectionRelMae = 0;
    /// sum frame / sum truth over the same pixels and channels: each term's bias, apart from
    /// the per-pixel scatter its relative MAE adds to it.
    double specularMeanRatio = 0;
    double reflectionMeanRatio = 0;
    /// The point lights' relative MAE and mean ratio (as specular's), where
    /// Evaluator::scorePointLights was asked for them (two renders of their own); else NaN.
    double pointLightsRelMae = std::numeric_limits<double>::quiet_NaN();
    double pointLightsMeanRatio = std::numeric_limits<double>::quiet_NaN();
    double finalPsnr = 0;  ///< dB, sRGB 8-bit RGB
    double finalSsim = 0;  ///< mean over R, G, B
    double finalFlip = 0;  ///< mean LDR-FLIP at kFlipPixelsPerDegree; lower is better
};

/// sum |frame - truth| / sum |truth| over the RGB of pixels where `scored` is set: a term's
/// relative mean absolute error.
double relativeMae(const Image& frame, const Image& truth, const Mask& scored);
/// sum frame / sum truth over the RGB of pixels where `scored` is set.
double meanRatio(const Image& frame, const Image& truth, const Mask& scored);

/// Half-width of the penumbra band TermErrors::shadowOverPenumbra is counted over.
inline constexpr int kPenumbraBandPixels = 2;

struct SceneCase {
    std::string name;
    std::string scenePath;  ///< glTF; empty = the renderer's default scene
    core::FrameDesc desc;   ///< size, camera, light; quality is the sweep's starting point
};

/// The stages every scored frame needs (all from one render).
std::vector<core::Stage> evaluationStages();
/// The quality the `final` reference is rendered at: every cost knob at its top value.
core::Quality topQuality(const core::Quality& base);
/// The asset paths the renderer resolves for "default" scene and sky.
std::string defaultScenePath(const std::string& assetDir);
std::string skyPath(const std::string& assetDir, const std::string& sky);

class Evaluator {
public:
    Evaluator(render::Renderer& renderer, const SceneCase& sceneCase, const std::string& assetDir,
              const ReferenceOptions& options);
    ~Evaluator();

    /// Renders `desc` (stages and format are overridden for scoring) and scores it.
    core::FrameImage render(core::FrameDesc desc) const;
    /// Makes `desc` the last of `frames` temporal frames (quality.temporal taa, supersample 1,
    /// one new history) and renders the frames before it into that history, along a camera
    /// orbit of `degPerS` degrees a second at 30 frames a second that ends at desc's view (0: at
    /// rest): the history a session's frame has after `frames` frames. The caller renders desc.
    void runUpTemporalHistory(core::FrameDesc& desc, int frames, double degPerS) const;
    /// GPU ms of `desc` as `bodhi serve` sends it: the final stage alone as JPEG at its
    /// jpegQuality, through the renderer's GPU encoder where it has one, every pass timed. The
    /// fastest of `repeats` renders that follow unmeasured ones back to back, at least `repeats`
    /// of them and for at least `warmupMs` of wall time: maps the setting redraws are drawn by
    /// then, and the GPU's clocks, down while the CPU scored the last setting (an idle data-centre
    /// GPU can drop to a fifth of its clock), are up again.
    double servedGpuMs(core::FrameDesc desc, int repeats, double warmupMs) const;
    /// Scores a frame rendered with `quality`: its SSAO radius picks the AO truth, and a
    /// supersampled frame's shadow and AO stages (box-filtered over k x k samples) are scored
    /// against truths averaged over the same k x k sub-pixel positions (areaTruth), not through
    /// pixel centres.
    TermErrors score(const core::FrameImage& frame, const core::Quality& quality) const;
    /// The diffuse truth of a frame of the reference's size: albedo x traced sky light / pi.
    Image diffuseTruth() const;
    /// The shadow and AO truths a frame rendered with `quality` is scored against.
    const Image& shadowTruth(const core::Quality& quality) const;
    const Image& aoTruth(const core::Quality& quality) const;
    /// The point lights' relative MAE and mean ratio (as specular's) of `desc` rendered as asked:
    /// the frame's point-light light is its composite less the composite of the same desc without
    /// point lights (two renders; the lights have no stage of their own), against
    /// TermTruths::pointLights. Left NaN where the desc differs from the reference's in its
    /// lights or size, or the tracer refuses the scene.
    void scorePointLights(const core::FrameDesc& desc, TermErrors& errors) const;
    /// Scores an 8-bit final image (e.g. a decoded JPEG) of the full frame size.
    void scoreFinal(const Image& finalRgb, TermErrors& errors) const;
    /// The specular and reflection stages against the tracer's truths (NaN where not scored).
    void scoreSpecularAndReflection(const core::FrameImage& frame, TermErrors& errors) const;

    const Reference& reference() const { return mReference; }
    const GBuffer& gbuffer() const { return mGBuffer; }
    const Image& referenceFinal() const { return mReferenceFinal; }
    const SceneCase& sceneCase() const { return mCase; }
    /// Whether the final term is scored against the path-traced truth (finalTruthSpp > 0).
    bool finalAgainstTruth() const { return mOptions.finalTruthSpp > 0; }
    const std::array<glm::vec3, 9>& sh() const { return mSh; }
    /// The renderer's irradiance map of the sky (what the diffuse stage samples).
    const scene::IrradianceMap& irradianceMap() const { return mIrradianceMap; }
    /// What the reference traced: the CPU scene, its rays, the sky, the frame's matrices/lights.
    const scene::Scene& cpuScene() const { return mScene; }
    const RayScene& rays() const { return *mRays; }
    const scene::LatLong& sky() const { return mSky; }
    /// The path tracer of the same scene (its displaced height fields kept between renders);
    /// throws the tracer's refusal where it refuses the scene (alpha cut-outs).
    const PathTracer& tracer() const;
    /// The specular, reflection and point-light truths of the frame, traced once (empty where
    /// the tracer refuses the scene).
    const TermTruths& termTruths() const { return mTerms; }
    /// The reflection truth's own noise relative to its mean: sum |even - odd| / 2 over
    /// sum |truth|, the expected |truth - converged| of the full estimate, over the scored pixels.
    double reflectionTruthNoise() const { return mReflectionNoise; }
    /// How many pixels the specular, reflection and point-light figures are over.
    std::size_t termTruthPixels() const;
    const render::FrameSetup& setup() const { return mSetup; }
    /// The AO truth's radius at the frame's quality, in world units.
    float aoRadiusWorld() const { return mOptions.aoRadius; }
    /// AO truth at another radius (traced on first use, then cached).
    const Image& aoTruth(float radius) const;

private:
    /// One stage of `desc` rendered as float data (EXR), `channels` wide.
    Image renderStage(core::FrameDesc desc, core::Stage stage, int channels) const;
    /// The specular, reflection and point-light truths and the pixels they score.
    void traceTermTruths(const scene::Scene& cpu, const scene::LatLong& env,
                         const ReferenceOptions& options);
    render::Renderer& mRenderer;
    SceneCase mCase;
    ReferenceOptions mOptions;
    scene::Scene mScene;
    scene::LatLong mSky;
    render::FrameSetup mSetup;
    std::unique_ptr<RayScene> mRays;
    std::unique_ptr<PathTracer> mTracer;  ///< null where it refuses the scene
    std::string mTracerRefusal;
    TermTruths mTerms;
    /// The pixels the term truths score: the truth's centre ray and the G-buffer both hit.
    Mask mTermScored;
    double mReflectionNoise = 0;
    GBuffer mGBuffer;
    Reference mReference;
    std::array<glm::vec3, 9> mSh{};
    scene::IrradianceMap mIrradianceMap;
    Image mReferenceFinal;
    mutable std::map<float, Image> mAoByRadius;
    /// Shadow and AO truths traced at k x the size and box-filtered down, by (k, AO radius).
    struct AreaTruth {
        Image shadow, ao;
    };
    const AreaTruth& areaTruth(int supersample, float aoRadius) const;
    /// The depth and normals of `desc` (one sample a pixel) as world-space surface points.
    GBuffer renderGBuffer(core::FrameDesc desc, const render::FrameSetup& setup) const;
    mutable std::map<std::pair<int, float>, AreaTruth> mAreaTruths;
    /// The frame's diffuse with sky occlusion off (albedo x unoccluded map irradiance / pi):
    /// the diffuse truth's albedo, and what a frame's sky occlusion is read against.
    Image mDiffuseOpen;
    /// World units of the renderer's AO radius per unit of quality.ssao_radius.
    float mAoScale = 1.0f;
    Image mSunWeight;  ///< max(0, N.L) per pixel
    Mask mSunLit;      ///< N.L > 0.1: where shadow misclassification is counted
};

/// What `options` score the final term against, in words (the sweep's JSON and chart).
std::string finalReferenceName(const ReferenceOptions& options);

/// RGB of the final stage, 0..1 (from its sRGB 8-bit display data).
Image finalRgb(const core::FrameImage& frame);

}  // namespace bodhi::accuracy
