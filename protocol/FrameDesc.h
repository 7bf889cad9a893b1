#pragma once
// FrameDesc: everything one frame depends on. It flows protocol -> server -> renderer unchanged.
// Plain data with documented defaults; validation lives in Validate.h (ranges) and the JSON layer.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/Stage.h"

namespace bodhi::protocol {

using Vec3 = std::array<float, 3>;

enum class ImageFormat : std::uint8_t { Jpeg, Png, Exr };

/// Who rasterises the G-buffer and the shadow map: compute shaders (a visibility buffer; far
/// faster on compute-class GPUs with few raster units) or the GPU's raster units. Auto takes
/// compute where the GPU has 64-bit atomics (one pass) and the raster units elsewhere (e.g. Mesa
/// llvmpipe, where the portable two-pass compute path is slower than its raster).
enum class Raster : std::uint8_t { Auto, Compute, Hardware };

struct Camera {
    Vec3 eye{2.2f, 1.3f, 2.6f};
    Vec3 target{0.0f, 0.45f, 0.0f};
    Vec3 up{0.0f, 1.0f, 0.0f};
    float fovDeg = 40.0f;     ///< vertical field of view, (1, 170)
    float nearPlane = 0.05f;  ///< view units, > 0
    float farPlane = 100.0f;  ///< view units, > near
};

struct DirectionalLight {
    Vec3 direction{0.5f, -0.72f, -0.48f};  ///< direction the light travels (towards the scene)
    Vec3 color{1.0f, 0.95f, 0.88f};        ///< linear RGB, each in [0, 1000]
    float intensity = 12.0f;               ///< [0, 1000]
};

/// Point lights placed on a ring around the directional light's axis (as in the original demo);
/// their colour is multiplied by the environment sample in their direction.
struct PointLights {
    int count = 12;          ///< [0, kMaxPointLights]
    float intensity = 1.5f;  ///< [0, 1000]
    float radius = 1.6f;     ///< range of each light in view units, (0, 1000]
};

/// Screen-space AO method (docs/accuracy.md compares both against ray-traced AO).
enum class SsaoMethod { Crytek, Gtao };
/// Wire names, indexed by the enum: the one list they are defined in (JSON, CLI, auto table).
inline constexpr std::array<std::string_view, 2> kSsaoMethodNames{"crytek", "gtao"};
/// The enum value named `name`, or -1.
template <std::size_t N>
constexpr int enumIndex(const std::array<std::string_view, N>& names, std::string_view name) {
    for (std::size_t i = 0; i < N; ++i)
        if (names[i] == name) return int(i);
    return -1;
}

struct Quality {
    int shadowMapSize = 4096;     ///< VSM resolution, [64, 8192], square
    int poissonTaps = 12;         ///< Poisson filter taps on the VSM, [1, 32]
    float poissonRadius = 1.5f;   ///< Poisson kernel radius in shadow-map texels, [0, 16]
    float bleedReduction = 0.3f;  ///< linstep amount against light bleeding, [0, 0.99]
    float minVariance = 2e-5f;    ///< Chebyshev min-variance clamp, [0, 0.01]
    int ssaoSamples = 16;         ///< depth taps, [1, 64] (GTAO: floor(n / 8) slices, at least 1)
    float ssaoRadius = 0.35f;     ///< view units, (0, 10]
    int ssaoBlurTaps = 16;        ///< SSAO blur taps, [0, 64]; 0 = no blur
    bool edgeBlur = true;         ///< Sobel-driven edge blur in post
    bool parallax = true;         ///< relief mapping from the height map
    float parallaxScale = 0.04f;  ///< height-map depth in UV units, [0, 0.2]
    bool computePasses = true;    ///< screen-space passes as compute (false: fragment shaders)
    /// kSsaoMethodNames. GTAO by default: the only method within AO MAE 0.05 of the ray-traced
    /// truth (0.048 at 16 taps, 320x180; Crytek 0.068 at 10, 0.053 at 64; docs/accuracy.md).
    SsaoMethod ssaoMethod = SsaoMethod::Gtao;
    Raster raster = Raster::Auto;  ///< who rasterises the G-buffer and the shadow map
    /// Level of detail: each mesh drawn at the coarsest level whose triangles average at most
    /// this many pixels (and whose error stays under half a pixel), [0, 64]; 0 = full detail.
    /// Off by default: at 1 px the position error is bounded but the interpolated normals of
    /// the coarser levels moved the AO and shadow guards past their bounds (0.106 / 0.050 MAE
    /// at 256x144); a default waits for its accuracy sweep against the reference.
    float lodPixels = 0.0f;
};

struct FrameDesc {
    int width = 1280;                         ///< [16, kMaxImageSide]
    int height = 720;                         ///< [16, kMaxImageSide]
    std::vector<Stage> stages{Stage::Final};  ///< stages to return; all come from one frame
    std::string scene = "default";
    std::optional<Camera> camera;  ///< absent: the scene's own framing camera
    DirectionalLight light;
    PointLights pointLights;
    float exposure = 0.42f;       ///< linear multiplier, (0, 1000]
    std::string sky = "default";  ///< environment name (GET /api/v1/scenes lists them)
    /// quality=auto (JSON `"quality": "auto"`): `quality` and `jpegQuality` are replaced, right
    /// before rendering, by the settings `bodhi quality` chose for this scene
    /// (protocol/AutoQualityTable.h). While unapplied, `quality` holds the defaults.
    bool autoQuality = false;
    Quality quality;
    ImageFormat format = ImageFormat::Jpeg;
    int jpegQuality = 85;  ///< [1, 100]
};

inline constexpr int kMaxImageSide = 8192;
inline constexpr int kMaxPointLights = 4096;

}  // namespace bodhi::protocol
