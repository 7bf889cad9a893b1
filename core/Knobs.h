#pragma once
// The one definition of what a FrameDesc may hold: the quality knobs (member, wire name, CLI
// flag, range, description, sweep values) and the ranges of every other field. Defaults are the
// member initialisers of FrameDesc.h, read here through Quality{} / FrameDesc{}. Everything else
// derives from these tables: validation (Validate.cpp), the quality=auto table
// (AutoQualityTable.cpp), JSON read/write (protocol/Json.cpp), GET /api/v1/schema, the field
// table in protocol/PROTOCOL.md and the schema in protocol/openapi.yaml (protocol/Schema.h;
// tests/protocol/SchemaTest.cpp checks both docs, BODHI_BLESS=1 rewrites them), the `bodhi` flags
// and their --help (app/), the sweep CSV (accuracy/) and the web client's defaults and ranges.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "core/FrameDesc.h"

namespace bodhi::core {

/// Valid values: [lo, hi], with either end open.
struct Range {
    double lo = 0, hi = 0;
    bool loOpen = false, hiOpen = false;
    constexpr bool contains(double v) const {
        return (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi);
    }
};
/// "[64, 8192]", "(0, 10]".
std::string describe(const Range& r);

/// Positions farther than this lose all depth precision in float; rejected rather than rendered
/// as noise.
inline constexpr double kMaxCoordinate = 1e6;
/// Sky occlusion's most directions (the renderer's uniform block holds this many; it checks).
inline constexpr int kMaxSkyOcclusionDirections = 64;
/// quality.supersample's largest factor.
inline constexpr int kMaxSupersample = 4;

/// A FrameDesc field outside `quality`: its JSON path, its range, whether it is an integer.
struct FieldRange {
    std::string_view path;
    std::string_view flag;  ///< the `bodhi render` flag that sets it ("" when none)
    Range range;
    bool integer = false;
    std::string_view description;
};

namespace field {
inline constexpr FieldRange kWidth{
    "width", "--size", {16, kMaxImageSide}, true, "image width in pixels"};
inline constexpr FieldRange kHeight{
    "height", "--size", {16, kMaxImageSide}, true, "image height in pixels"};
inline constexpr FieldRange kCoordinate{"camera.eye",
                                        "--eye",
                                        {-kMaxCoordinate, kMaxCoordinate},
                                        false,
                                        "each coordinate of a position"};
inline constexpr FieldRange kFovDeg{
    "camera.fov_deg", "--fov", {1, 170, true, true}, false, "vertical field of view in degrees"};
inline constexpr FieldRange kNear{
    "camera.near", "--near", {0, kMaxCoordinate, true}, false, "near plane, view units"};
inline constexpr FieldRange kFar{
    "camera.far", "--far", {0, kMaxCoordinate, true}, false, "far plane, view units, > near"};
inline constexpr FieldRange kLightColor{
    "light.color", "--light-color", {0, 1000}, false, "linear RGB of the sun, each channel"};
inline constexpr FieldRange kLightIntensity{
    "light.intensity", "--light-intensity", {0, 1000}, false, "the sun's intensity"};
inline constexpr FieldRange kPointLightCount{"point_lights.count",
                                             "--point-lights",
                                             {0, kMaxPointLights},
                                             true,
                                             "point lights on a ring around the sun axis"};
inline constexpr FieldRange kPointLightIntensity{
    "point_lights.intensity", "", {0, 1000}, false, "each point light's intensity"};
inline constexpr FieldRange kPointLightRadius{
    "point_lights.radius", "", {0, 1000, true}, false, "each point light's range, view units"};
inline constexpr FieldRange kExposure{"exposure",
                                      "--exposure",
                                      {0, 1000, true},
                                      false,
                                      "linear exposure multiplier before tone mapping"};
inline constexpr FieldRange kJpegQuality{
    "jpeg_quality", "--jpeg-quality", {1, 100}, true, "JPEG quality"};
}  // namespace field

/// Every FieldRange, in document order.
inline constexpr std::array<const FieldRange*, 13> kFieldRanges{&field::kWidth,
                                                                &field::kHeight,
                                                                &field::kCoordinate,
                                                                &field::kFovDeg,
                                                                &field::kNear,
                                                                &field::kFar,
                                                                &field::kLightColor,
                                                                &field::kLightIntensity,
                                                                &field::kPointLightCount,
                                                                &field::kPointLightIntensity,
                                                                &field::kPointLightRadius,
                                                                &field::kExposure,
                                                                &field::kJpegQuality};

/// One quality knob. Enums are read and written by name and valued by their index.
struct QualityKnob {
    using Member = std::variant<int Quality::*, float Quality::*, bool Quality::*,
                                SsaoMethod Quality::*, Raster Quality::*, ShadowFit Quality::*,
                                ShadowFilter Quality::*, Temporal Quality::*>;
    std::string_view wire;  ///< JSON key in "quality", the sweep CSV column, the knob's name
    /// Command-line flag. A bool's flag sets it to the opposite of its default (--no-parallax).
    std::string_view flag;
    std::string_view metavar;  ///< the flag's value in --help ("N", "X"); empty for bools
    Member member;
    Range range;                                ///< int and float knobs
    std::span<const std::string_view> names{};  ///< enum knobs: the names, by index
    std::string_view description;
    std::span<const double> sweep{};  ///< values `bodhi quality` sweeps (empty: not swept)
    /// Swept, but scored after a history of frames (temporal accumulation), which a REST frame
    /// never has: quality=auto does not choose it.
    bool needsHistory = false;

    enum class Kind : std::uint8_t { Int, Float, Bool, Enum };
    constexpr Kind kind() const {
        switch (member.index()) {
            case 0:
                return Kind::Int;
            case 1:
                return Kind::Float;
            case 2:
                return Kind::Bool;
            default:
                return Kind::Enum;
        }
    }
    /// The knob's value in `q` (enums: their index, bools: 0 or 1).
    constexpr double get(const Quality& q) const {
        return std::visit([&](auto m) { return toDouble(q.*m); }, member);
    }
    /// Sets it from a value in its range (enums: an index, bools: 0 or 1).
    constexpr void set(Quality& q, double v) const {
        std::visit(
            [&](auto m) {
                using T = std::remove_reference_t<decltype(q.*m)>;
                if constexpr (std::is_same_v<T, float>)
                    q.*m = float(v);
                else if constexpr (std::is_same_v<T, bool>)
                    q.*m = v != 0;
                else
                    q.*m = T(int(v));
            },
            member);
    }
    constexpr double defaultValue() const { return get(Quality{}); }
    /// The name of enum value `i` ("" out of range or not an enum).
    constexpr std::string_view name(int i) const {
        return i >= 0 && std::size_t(i) < names.size() ? names[std::size_t(i)] : "";
    }

private:
    template <class T>
    static constexpr double toDouble(T v) {
        if constexpr (std::is_enum_v<T>)
            return double(int(v));
        else
            return double(v);
    }
};

namespace detail {
inline constexpr std::array<double, 5> kSweepShadowMap{256, 512, 1024, 2048, 4096};
inline constexpr std::array<double, 7> kSweepPoissonTaps{1, 4, 8, 12, 16, 24, 32};
inline constexpr std::array<double, 6> kSweepBleed{0.0, 0.1, 0.2, 0.3, 0.5, 0.7};
inline constexpr std::array<double, 6> kSweepSsaoSamples{4, 8, 10, 16, 32, 64};
inline constexpr std::array<double, 5> kSweepSsaoRadius{0.15, 0.25, 0.35, 0.5, 0.75};
inline constexpr std::array<double, 5> kSweepSsaoBlur{0, 4, 9, 16, 25};
inline constexpr std::array<double, 2> kSweepSsaoMethod{0, 1};
inline constexpr std::array<double, 2> kSweepShadowFilter{0, 1};
inline constexpr std::array<double, 5> kSweepEvsmExponent{5, 10, 20, 30, 40};
inline constexpr std::array<double, 4> kSweepSkyDirections{8, 16, 32, 64};
inline constexpr std::array<double, 4> kSweepSkySize{128, 256, 512, 1024};
inline constexpr std::array<double, 3> kSweepSkyScale{1, 2, 4};
inline constexpr std::array<double, 2> kSweepSupersample{1, 2};
inline constexpr std::array<double, 2> kSweepTemporal{0, 1};
inline constexpr std::array<double, 4> kSweepRenderScale{0.5, 0.67, 0.75, 1.0};
}  // namespace detail

inline constexpr std::array<QualityKnob, 27> kQualityKnobs{{
    {"shadow_map_size",
     "--shadow-map-size",
     "N",
     &Quality::shadowMapSize,
     {64, 8192},
     {},
     "VSM resolution (square)",
     detail::kSweepShadowMap},
    {"poisson_taps",
     "--poisson-taps",
     "N",
     &Quality::poissonTaps,
     {1, 32},
     {},
     "Poisson filter taps on the VSM",
     detail::kSweepPoissonTaps},
    {"poisson_radius",
     "--poisson-radius",
     "X",
     &Quality::poissonRadius,
     {0, 16},
     {},
     "Poisson kernel radius in shadow-map texels"},
    {"bleed_reduction",
     "--bleed",
     "X",
     &Quality::bleedReduction,
     {0, 0.99},
     {},
     "linstep amount against VSM light bleeding",
     detail::kSweepBleed},
    {"min_variance",
     "--min-variance",
     "X",
     &Quality::minVariance,
     {0, 0.01},
     {},
     "Chebyshev min-variance clamp"},
    {"shadow_filter",
     "--shadow-filter",
     "NAME",
     &Quality::shadowFilter,
     {0, kShadowFilterNames.size() - 1},
     kShadowFilterNames,
     "sun shadow filter: variance (2 moments, RG32F) or exponential variance shadow maps (4 "
     "moments, RGBA32F)",
     detail::kSweepShadowFilter},
    {"evsm_exponent",
     "--evsm-exponent",
     "X",
     &Quality::evsmExponent,
     {1, 42},
     {},
     "EVSM warp exponent (both warps); 42 is the most fp32 moments hold",
     detail::kSweepEvsmExponent},
    {"ssao_samples",
     "--ssao-samples",
     "N",
     &Quality::ssaoSamples,
     {1, 64},
     {},
     "SSAO depth taps (GTAO: floor(n / 8) slices, at least 1)",
     detail::kSweepSsaoSamples},
    {"ssao_radius",
     "--ssao-radius",
     "X",
     &Quality::ssaoRadius,
     {0, 10, true},
     {},
     "SSAO radius in view units",
     detail::kSweepSsaoRadius},
    {"ssao_blur_taps",
     "--ssao-blur-taps",
     "N",
     &Quality::ssaoBlurTaps,
     {0, 64},
     {},
     "depth-aware SSAO blur taps; 0 = no blur",
     detail::kSweepSsaoBlur},
    {"ssao_method",
     "--ssao-method",
     "NAME",
     &Quality::ssaoMethod,
     {0, kSsaoMethodNames.size() - 1},
     kSsaoMethodNames,
     "screen-space AO method (the ssao stage; it darkens the final only where sky_occlusion is "
     "off)",
     detail::kSweepSsaoMethod},
    {"edge_blur",
     "--no-edge-blur",
     "",
     &Quality::edgeBlur,
     {0, 1},
     {},
     "Sobel-driven edge blur and isolated-pixel clamp in post"},
    {"parallax",
     "--no-parallax",
     "",
     &Quality::parallax,
     {0, 1},
     {},
     "relief mapping from the height map"},
    {"parallax_fade",
     "--parallax-fade",
     "",
     &Quality::parallaxFade,
     {0, 1},
     {},
     "fade relief mapping out where a pixel covers 1-4 height-map texels or more (less shimmer "
     "on distant ground, less relief)"},
    {"parallax_scale",
     "--parallax-scale",
     "X",
     &Quality::parallaxScale,
     {0, 0.2},
     {},
     "height-map depth in UV units"},
    {"compute_passes",
     "--no-compute-passes",
     "",
     &Quality::computePasses,
     {0, 1},
     {},
     "screen-space passes as compute shaders (false: fragment shaders)"},
    {"raster",
     "--raster",
     "NAME",
     &Quality::raster,
     {0, kRasterNames.size() - 1},
     kRasterNames,
     "who rasterises the G-buffer and the shadow map (auto: compute where the GPU has 64-bit "
     "atomics, else the raster units)"},
    {"lod_pixels",
     "--lod-pixels",
     "X",
     &Quality::lodPixels,
     {0, 64},
     {},
     "level of detail: coarsest level whose triangles average at most this many pixels; "
     "0 = full detail"},
    {"shadow_fit",
     "--shadow-fit",
     "NAME",
     &Quality::shadowFit,
     {0, kShadowFitNames.size() - 1},
     kShadowFitNames,
     "what the sun's shadow map covers: the whole scene (reused while only the camera moves) "
     "or what the view sees receive shadow (sharper; redrawn when the view moves)"},
    {"sky_occlusion",
     "--no-sky-occlusion",
     "",
     &Quality::skyOcclusion,
     {0, 1},
     {},
     "the sky's light (diffuse and reflected) shadowed by the scene itself, through a depth map "
     "seen from each of sky_occlusion_directions directions"},
    {"sky_occlusion_directions",
     "--sky-occlusion-directions",
     "N",
     &Quality::skyOcclusionDirections,
     {4, kMaxSkyOcclusionDirections},
     {},
     "directions the sky's light is split into for sky occlusion (one depth map each)",
     detail::kSweepSkyDirections},
    {"sky_occlusion_size",
     "--sky-occlusion-size",
     "N",
     &Quality::skyOcclusionSize,
     {32, 2048},
     {},
     "side of each sky-occlusion depth map in texels (over the scene's bounding sphere)",
     detail::kSweepSkySize},
    {"sky_occlusion_scale",
     "--sky-occlusion-scale",
     "N",
     &Quality::skyOcclusionScale,
     {1, 4},
     {},
     "sky occlusion is traced at one pixel in N x N and upsampled by depth and normal "
     "(1: every pixel)",
     detail::kSweepSkyScale},
    {"supersample",
     "--supersample",
     "N",
     &Quality::supersample,
     {1, kMaxSupersample},
     {},
     "samples a pixel along each axis: rendered at N x the size, box-filtered down in the final "
     "pass (N² the cost; every stage is returned at the asked size; width and height x N at "
     "most the largest image side)",
     detail::kSweepSupersample},
    {"temporal",
     "--temporal",
     "NAME",
     &Quality::temporal,
     {0, kTemporalNames.size() - 1},
     kTemporalNames,
     "temporal accumulation: sub-pixel jitter resolved against the session's reprojected "
     "history (taa; a frame without history starts one); auto: taa for a session's video "
     "frames, off for any other",
     detail::kSweepTemporal,
     true},
    {"render_scale",
     "--render-scale",
     "X",
     &Quality::renderScale,
     {0.5, 1},
     {},
     "with temporal taa: the passes before the resolve run at this fraction of the size and "
     "the resolve writes the asked size (temporal upscaling; ignored without taa)",
     detail::kSweepRenderScale,
     true},
    {"temporal_sharpen",
     "--temporal-sharpen",
     "X",
     &Quality::temporalSharpen,
     {0, 1},
     {},
     "with temporal taa: sharpening of the resolved frame (an unsharp mask kept within the "
     "range of the pixel's 4 neighbours; 0 off; ignored without taa)"},
}};

/// The knob named `wire`, at compile time (static_asserts on a knob's range).
consteval const QualityKnob& knobNamed(std::string_view wire) {
    for (const auto& k : kQualityKnobs)
        if (k.wire == wire) return k;
    throw "no such quality knob";
}

/// A bool knob's flag is its wire name with dashes, behind "--no-" where the default is on
/// (`parallax` -> --no-parallax, `parallax_fade` -> --parallax-fade), so a flag says what it sets.
constexpr bool boolFlagNamesItsKnob(const QualityKnob& k) {
    const auto* member = std::get_if<bool Quality::*>(&k.member);
    if (!member) return true;
    std::string_view flag = k.flag;
    const std::string_view prefix = Quality{}.*(*member) ? "--no-" : "--";
    if (flag.substr(0, prefix.size()) != prefix) return false;
    flag.remove_prefix(prefix.size());
    if (flag.size() != k.wire.size()) return false;
    for (std::size_t i = 0; i < flag.size(); ++i)
        if (flag[i] != (k.wire[i] == '_' ? '-' : k.wire[i])) return false;
    return true;
}
static_assert(
    [] {
        for (const auto& k : kQualityKnobs)
            if (!boolFlagNamesItsKnob(k)) return false;
        return true;
    }(),
    "a bool knob's flag must be --<wire> (default off) or --no-<wire> (default on)");

/// The knob whose wire name (or flag) is `s`, or null.
const QualityKnob* findKnob(std::string_view wire);
const QualityKnob* findKnobByFlag(std::string_view flag);

/// "[64, 8192]" for numbers, "crytek, gtao" for enums, "true, false" for bools.
std::string describeValues(const QualityKnob& k);
/// The knob's value as text: "4096", "0.35", "gtao", "true".
std::string knobText(const QualityKnob& k, const Quality& q);
/// knobText of the default.
std::string describeDefault(const QualityKnob& k);

/// A bound or a default as the docs write it: whole numbers in full (1000000, not 1e+06), the
/// rest shortest ("%g").
std::string numberText(double v);
/// numberText of `v` read as a float (float knobs hold floats: 2e-05, not 1.99999994e-05).
std::string floatText(double v);

}  // namespace bodhi::core
