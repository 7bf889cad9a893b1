#include "core/Validate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/Knobs.h"

namespace bodhi::core {
namespace {

[[noreturn]] void fail(std::string_view path, const std::string& msg) {
    throw ValidationError(std::string(path), msg);
}

void finite(const std::string& path, float v) {
    if (!std::isfinite(v)) fail(path, "must be a finite number");
}

// Closed or open bounds: `loOpen` means v must be strictly greater than lo.
void range(const std::string& path, float v, float lo, float hi, bool loOpen = false,
           bool hiOpen = false) {
    finite(path, v);
    const bool below = loOpen ? !(v > lo) : !(v >= lo);
    const bool above = hiOpen ? !(v < hi) : !(v <= hi);
    if (below || above) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "must be in %c%g, %g%c", loOpen ? '(' : '[', double(lo),
                      double(hi), hiOpen ? ')' : ']');
        fail(path, buf);
    }
}

void check(const std::string& path, double v, const Range& r, bool integer) {
    if (integer) {
        if (!r.contains(v)) fail(path, "must be an integer in " + describe(r));
        return;
    }
    range(path, float(v), float(r.lo), float(r.hi), r.loOpen, r.hiOpen);
}

// A field by its own path (kFieldRanges).
void check(const FieldRange& f, double v) {
    check(std::string(f.path), v, f.range, f.integer);
}

void vec3InBox(const std::string& path, const Vec3& v, const FieldRange& f = field::kCoordinate) {
    for (std::size_t i = 0; i < 3; ++i)
        check(path + "[" + std::to_string(i) + "]", v[i], f.range, false);
}

double length2(const Vec3& v) {
    return double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2];
}

bool nameChar(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
}

void nameOk(const std::string& path, const std::string& s) {
    // Names reach file lookups in the renderer: keep them to a safe alphabet, no path separators.
    if (s.empty() || s.size() > 128) fail(path, "must be 1 to 128 characters");
    for (char c : s)
        if (!nameChar(c)) fail(path, "may contain only letters, digits, '_', '-' and '.'");
    if (s.find("..") != std::string::npos) fail(path, "may not contain '..'");
}

}  // namespace

bool isValidName(std::string_view name) {
    return !name.empty() && name.size() <= 128 && std::all_of(name.begin(), name.end(), nameChar) &&
           name.find("..") == std::string_view::npos;
}

void validate(const FrameDesc& d) {
    check(field::kWidth, d.width);
    check(field::kHeight, d.height);
    if (d.stages.empty()) fail("stages", "must name at least one stage");
    if (d.stages.size() > kStageCount) fail("stages", "more entries than there are stages");
    for (std::size_t i = 0; i < d.stages.size(); ++i) {
        if (static_cast<std::size_t>(d.stages[i]) >= kStageCount)
            throw ValidationError("stages[" + std::to_string(i) + "]", "unknown stage",
                                  ValidationError::Kind::UnknownStage);
        for (std::size_t k = 0; k < i; ++k)
            if (d.stages[k] == d.stages[i])
                fail("stages[" + std::to_string(i) + "]", "stage listed twice");
    }
    nameOk("scene", d.scene);
    if (d.camera) {
        const Camera& c = *d.camera;
        vec3InBox("camera.eye", c.eye);
        vec3InBox("camera.target", c.target);
        vec3InBox("camera.up", c.up);
        check(field::kFovDeg, c.fovDeg);
        check(field::kNear, c.nearPlane);
        check(field::kFar, c.farPlane);
        if (!(c.farPlane > c.nearPlane)) fail("camera.far", "must be greater than camera.near");
        const Vec3 dir{c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]};
        if (length2(dir) < 1e-12) fail("camera.target", "must differ from camera.eye");
        if (length2(c.up) < 1e-12) fail("camera.up", "must not be the zero vector");
        // A look-at with up parallel to the view direction has no defined basis (NaN matrix).
        const Vec3 cr{dir[1] * c.up[2] - dir[2] * c.up[1], dir[2] * c.up[0] - dir[0] * c.up[2],
                      dir[0] * c.up[1] - dir[1] * c.up[0]};
        if (length2(cr) < 1e-12 * length2(dir) * length2(c.up))
            fail("camera.up", "must not be parallel to the view direction");
    }
    vec3InBox("light.direction", d.light.direction);
    if (length2(d.light.direction) < 1e-12) fail("light.direction", "must not be the zero vector");
    vec3InBox("light.color", d.light.color, field::kLightColor);
    check(field::kLightIntensity, d.light.intensity);
    check(field::kPointLightCount, d.pointLights.count);
    check(field::kPointLightIntensity, d.pointLights.intensity);
    check(field::kPointLightRadius, d.pointLights.radius);
    check(field::kExposure, d.exposure);
    nameOk("sky", d.sky);
    for (const auto& k : kQualityKnobs) {
        const double v = k.get(d.quality);
        const std::string path = "quality." + std::string(k.wire);
        if (k.kind() == QualityKnob::Kind::Enum && !k.range.contains(v))
            fail(path, "must be one of " + describeValues(k));
        if (k.kind() == QualityKnob::Kind::Int || k.kind() == QualityKnob::Kind::Float)
            check(path, v, k.range, k.kind() == QualityKnob::Kind::Int);
    }
    // Supersampling renders at supersample x the size: that size must be one a frame may have.
    // Supersampling is what accumulation replaces. (render_scale applies only with taa: without
    // it a frame renders at the asked size.)
    if (d.quality.temporal == Temporal::Taa && d.quality.supersample > 1)
        fail("quality.supersample",
             "must be 1 with quality.temporal = taa (accumulation "
             "replaces supersampling)");
    if (d.quality.supersample > 1 &&
        (std::int64_t(d.width) * d.quality.supersample > kMaxImageSide ||
         std::int64_t(d.height) * d.quality.supersample > kMaxImageSide))
        fail("quality.supersample",
             "width and height times supersample must be at most " + std::to_string(kMaxImageSide));
    if (std::size_t(d.format) >= kImageFormatNames.size())
        fail("format", "must be one of jpeg, png, exr, h264");
    // 4:2:0 video has no half chroma blocks.
    if (isVideo(d.format) && d.width % 2 != 0) fail("width", "must be even for format h264");
    if (isVideo(d.format) && d.height % 2 != 0) fail("height", "must be even for format h264");
    check(field::kJpegQuality, d.jpegQuality);
    if (std::size_t(d.jpegChroma) >= kJpegChromaNames.size())
        fail("jpeg_chroma", "must be one of 420, 444");
}

}  // namespace bodhi::core
