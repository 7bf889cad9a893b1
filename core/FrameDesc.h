#pragma once
// FrameDesc: everything one frame depends on. It flows protocol -> server -> renderer unchanged.
// Plain data; the member initialisers are the defaults. The valid ranges, wire names and flags
// are in core/Knobs.h, and core::validate (Validate.h) checks them.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "codec/JpegStream.h"
#include "core/Stage.h"

namespace bodhi::core {

using Vec3 = std::array<float, 3>;

/// How a frame's stages are encoded. H264 is a stream format: a session's final stage becomes
/// one H.264 access unit a frame (its other stages stay JPEG); REST renders refuse it.
enum class ImageFormat : std::uint8_t { Jpeg, Png, Exr, H264 };
/// Wire names, indexed by the enum (JSON also reads "jpg").
inline constexpr std::array<std::string_view, 4> kImageFormatNames{"jpeg", "png", "exr", "h264"};
/// Whether frames of this format form a stream (each depends on the ones before it).
constexpr bool isVideo(ImageFormat f) { return f == ImageFormat::H264; }

/// A JPEG's chroma sampling (`jpeg_chroma`): "420" halves Cb and Cr each way (the default, the
/// smaller stream), "444" keeps them at full resolution. Wire names indexed by the enum.
using JpegChroma = codec::jpeg::Chroma;
inline constexpr std::array<std::string_view, 2> kJpegChromaNames{"420", "444"};

/// Who rasterises the G-buffer and the shadow map: compute shaders (a visibility buffer; far
/// faster on compute-class GPUs with few raster units) or the GPU's raster units. Auto takes
/// compute where the GPU has 64-bit atomics (one pass) and the raster units elsewhere (e.g. Mesa
/// llvmpipe, where the portable two-pass compute path is slower than its raster).
enum class Raster : std::uint8_t { Auto, Compute, Hardware };
inline constexpr std::array<std::string_view, 3> kRasterNames{"auto", "compute", "hardware"};

struct Camera {
    Vec3 eye{2.2f, 1.3f, 2.6f};
    Vec3 target{0.0f, 0.45f, 0.0f};
    Vec3 up{0.0f, 1.0f, 0.0f};
    float fovDeg = 40.0f;     ///< vertical field of view, degrees
    float nearPlane = 0.05f;  ///< view units
    float farPlane = 100.0f;  ///< view units, > nearPlane
};

struct DirectionalLight {
    Vec3 direction{0.5f, -0.72f, -0.48f};  ///< direction the light travels (towards the scene)
    Vec3 color{1.0f, 0.95f, 0.88f};        ///< linear RGB
    float intensity = 12.0f;
};

/// Point lights placed on a ring around the directional light's axis (as in the original demo);
/// their colour is multiplied by the environment sample in their direction.
struct PointLights {
    int count = 12;
    float intensity = 1.5f;
    float radius = 1.6f;  ///< range of each light in view units
};

/// Screen-space AO method (docs/accuracy.md compares both against ray-traced AO).
enum class SsaoMethod { Crytek, Gtao };
/// Wire names, indexed by the enum: the one list they are defined in (core/Knobs.h uses it).
inline constexpr std::array<std::string_view, 2> kSsaoMethodNames{"crytek", "gtao"};
/// What the sun's orthographic shadow projection covers. `scene`: the scene's bounding sphere,
/// the same for every camera, so an orbiting camera under a fixed light reuses the map. `view`:
/// the part of the scene the camera can see receive shadow (its frustum clipped to the scene's
/// box, seen from the light), snapped to steps so it changes only when the view moves enough:
/// more texels where they are seen, for a light that moves every frame (the map is redrawn then
/// anyway), or a close-up.
enum class ShadowFit : std::uint8_t { Scene, View };
inline constexpr std::array<std::string_view, 2> kShadowFitNames{"scene", "view"};
/// Sun shadow filter: variance shadow maps (2 moments), or exponential VSM (4 moments, positive
/// and negative exponential warps of the depth: far less light bleeding where occluders stack).
enum class ShadowFilter : std::uint8_t { Vsm, Evsm };
/// How a frame uses earlier frames: not at all, temporal accumulation (a session's history), or
/// auto: accumulation for a frame coded as video in a session, none for any other (temporalOf).
enum class Temporal : std::uint8_t { Off, Taa, Auto };
inline constexpr std::array<std::string_view, 3> kTemporalNames{"off", "taa", "auto"};
inline constexpr std::array<std::string_view, 2> kShadowFilterNames{"vsm", "evsm"};
/// The enum value named `name`, or -1.
constexpr int enumIndex(std::span<const std::string_view> names, std::string_view name) {
    for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == name) return int(i);
    return -1;
}

/// The knobs: what each means and its range are in kQualityKnobs (core/Knobs.h).
struct Quality {
    int shadowMapSize = 4096;
    int poissonTaps = 12;
    float poissonRadius = 1.5f;
    float bleedReduction = 0.3f;
    float minVariance = 2e-5f;
    ShadowFilter shadowFilter = ShadowFilter::Vsm;
    /// EVSM's warp exponent c (both warps: exp(c x) and -exp(-c x), x = 2 depth - 1).
    float evsmExponent = 40.0f;
    int ssaoSamples = 16;
    float ssaoRadius = 0.35f;
    int ssaoBlurTaps = 16;
    bool edgeBlur = true;
    bool parallax = true;
    float parallaxScale = 0.04f;
    /// Off by default: fading relief mapping with distance halves the distant ground's shimmer
    /// but costs ~0.04 final SSIM against the path-traced truth (docs/accuracy.md).
    bool parallaxFade = false;
    bool computePasses = true;
    /// GTAO by default: the only method within AO MAE 0.05 of the ray-traced truth (0.048 at 16
    /// taps, 320x180; Crytek 0.068 at 10, 0.053 at 64; docs/accuracy.md).
    SsaoMethod ssaoMethod = SsaoMethod::Gtao;
    Raster raster = Raster::Auto;
    ShadowFit shadowFit = ShadowFit::Scene;
    /// Off by default: at 1 px the position error is bounded but the interpolated normals of
    /// the coarser levels moved the AO and shadow guards past their bounds (0.106 / 0.050 MAE
    /// at 256x144); a default waits for its accuracy sweep against the reference.
    float lodPixels = 0.0f;
    /// Sky occlusion (docs/accuracy.md, "Sky occlusion"): the sky's light shadowed at the scene's
    /// scale, which screen-space AO cannot see, from one depth map per direction of the sky.
    bool skyOcclusion = true;
    int skyOcclusionDirections = 64;
    int skyOcclusionSize = 512;
    /// Sky occlusion is traced at one pixel in scale x scale and upsampled by depth and normal:
    /// it is smooth, and at scale 1 it is the dearest screen pass at 1080p (docs/benchmarks.md).
    int skyOcclusionScale = 2;
    /// Samples a pixel along each axis: the frame is rendered at supersample x its size and
    /// box-filtered down in the final pass (supersample² the cost). 1 by default: the frame-cost
    /// budget; 2 is what the accuracy bound against the path-traced truth wants
    /// (docs/accuracy.md, "Supersampling").
    int supersample = 1;
    /// Temporal accumulation: each frame is jittered by a sub-pixel offset and resolved against
    /// the session's history (reprojected, rejected where wrong, clipped to the neighbourhood).
    /// Needs a history: a frame without one (a REST render) is the first frame of a history.
    /// Auto (the default) accumulates only a session's video frames (temporalOf): a video
    /// stream's P-frames carry what changes between frames, and the shimmer of frames not
    /// accumulated is change the viewer does not want. The accumulated stream is smaller and,
    /// decoded, closer to the path-traced truth, moving and at rest. A JPEG frame is coded
    /// alone: moving it gains nothing, and at rest still refinement serves it (docs/accuracy.md,
    /// "What the viewer sees").
    Temporal temporal = Temporal::Auto;
    /// With temporal accumulation: every pass before the resolve runs at this fraction of the
    /// asked size, and the resolve writes the asked size (temporal upscaling). Ignored without.
    float renderScale = 1.0f;
    /// With temporal accumulation: how much the resolved frame is sharpened in the final pass
    /// (0 off). The resolve resamples each frame's jittered samples onto the output pixels,
    /// which softens a moving view; the sharpening is bounded by the pixel's neighbours, so it
    /// steepens edges without overshooting them. Off by default: against the converged
    /// path-traced truth at 1080p it lowers SSIM, at rest and moving (docs/accuracy.md).
    float temporalSharpen = 0.0f;
};

/// The JPEG quality of a frame that asks for none: the service's, `bodhi render`'s and an auto
/// table entry's without one.
inline constexpr int kDefaultJpegQuality = 85;

struct FrameDesc {
    int width = 1280;
    int height = 720;
    std::vector<Stage> stages{Stage::Final};  ///< stages to return; all come from one frame
    std::string scene = "default";
    std::optional<Camera> camera;  ///< absent: the scene's own framing camera
    DirectionalLight light;
    PointLights pointLights;
    float exposure = 0.42f;       ///< linear multiplier
    std::string sky = "default";  ///< environment name (GET /api/v1/scenes lists them)
    /// quality=auto (JSON `"quality": "auto"`): `quality` and `jpegQuality` are replaced, right
    /// before rendering, by the settings `bodhi quality` chose for this scene
    /// (core/AutoQualityTable.h). While unapplied, `quality` holds the defaults.
    bool autoQuality = false;
    Quality quality;
    ImageFormat format = ImageFormat::Jpeg;
    int jpegQuality = kDefaultJpegQuality;
    JpegChroma jpegChroma = JpegChroma::Sub420;
    /// Not JSON: whether the renderer times each pass (FrameImage::passes) or only the whole
    /// frame (FrameImage::gpuTotalMs). Per-pass timer queries cost a few per cent of a 1080p
    /// frame's throughput (docs/benchmarks.md), so `bodhi serve` times every pass of one session
    /// frame in --pass-timing-every and of every REST render (X-Bodhi-Gpu-Ms).
    bool timePasses = true;
    /// The history a temporal frame accumulates into (0: none). Not on the wire: the server
    /// gives each session its own.
    std::uint64_t historyId = 0;
    /// Drop the history before this frame (a camera cut: nothing of the last view holds).
    bool historyReset = false;
};

/// The accumulation a frame gets, off or taa: auto is taa for a frame coded as video (H.264)
/// with a history (a session's) and not supersampled (supersampling replaces accumulation), off
/// for any other.
constexpr Temporal temporalOf(const FrameDesc& d) {
    if (d.quality.temporal != Temporal::Auto) return d.quality.temporal;
    return isVideo(d.format) && d.historyId != 0 && d.quality.supersample <= 1
               ? Temporal::Taa
               : Temporal::Off;
}

/// What the encoders need of a frame: its format and, for JPEG, quality and chroma sampling
/// (read after quality=auto has been applied: the table sets the JPEG quality).
struct Encoding {
    ImageFormat format = ImageFormat::Jpeg;
    int jpegQuality = kDefaultJpegQuality;
    JpegChroma jpegChroma = JpegChroma::Sub420;
};
inline Encoding encodingOf(const FrameDesc& d) {
    return {d.format, d.jpegQuality, d.jpegChroma};
}

inline constexpr int kMaxImageSide = 8192;
inline constexpr int kMaxPointLights = 4096;

}  // namespace bodhi::core
