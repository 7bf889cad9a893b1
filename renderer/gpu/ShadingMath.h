// Shading maths compiled both as GLSL (prepended to every shader) and as C++ (glm), so the unit
// tests check the very functions the GPU runs. Only the common subset of GLSL and glm is used.
#ifdef __cplusplus
#pragma once
#include <glm/glm.hpp>
#include "renderer/gpu/Shared.h"
namespace bodhi::gpu {
using namespace glm;
#define BODHI_FN inline
#define BODHI_OUT(T) T&
#else
#define BODHI_FN
#define BODHI_OUT(T) out T
#endif

BODHI_CONST(float, kPi, 3.14159265358979f)
BODHI_CONST(float, kMinRoughness, 0.045f)  // Filament's floor: below it fp16 overflows the peak
BODHI_CONST(float, kMinNdotV, 1e-5f)
// The G-buffer bends shading normals that face away from the eye to this cosine (speckles).
BODHI_CONST(float, kMinShadingNdotV, 0.02f)
BODHI_CONST(float, kMinParallaxViewZ, 0.3f)  // offset limiting: |offset| <= scale / 0.3f

// Linear view depth from window depth (0..1, standard GL depth range) of a perspective camera
// with near plane n and far plane f. The depth stage's EXR and the passes both use it.
BODHI_FN float linearDepthFromWindow(float depth, float n, float f) {
    float z = depth * 2.0f - 1.0f;
    return 2.0f * n * f / (f + n - z * (f - n));
}

// The albedo target's alpha: the specular parameters of metallic-roughness in one fp16 value, so
// the G-buffer needs no extra channel for metallic. A non-metal stores its dielectric F0 (< 1,
// Bodhi's own materials keep theirs exactly); a pixel with metallic m > 0 stores 1 + m, its
// non-metal part having glTF's kDielectricF0. fp16 resolves m to 1/1024 above 1.
BODHI_FN float encodeSpecular(float metallic, float dielectricF0) {
    return metallic > 0.0f ? 1.0f + min(metallic, 1.0f) : clamp(dielectricF0, 0.0f, 0.99f);
}
// Diffuse albedo and F0 from base colour and encodeSpecular(): F0 = mix(F0d, base, metallic),
// diffuse = base (1 - metallic).
BODHI_FN void decodeSpecular(vec3 base, float encoded, BODHI_OUT(vec3) diffuse,
                             BODHI_OUT(vec3) f0) {
    float metallic = encoded >= 1.0f ? min(encoded - 1.0f, 1.0f) : 0.0f;
    float f0d = encoded >= 1.0f ? kDielectricF0 : encoded;
    diffuse = base * (1.0f - metallic);
    f0 = mix(vec3(f0d), base, metallic);
}

// Spherical-harmonic irradiance (Ramamoorthi & Hanrahan 2001). sh[] already holds A_l * L_lm.
BODHI_FN vec3 shIrradiance(vec4 sh[9], vec3 n) {
    vec3 e = vec3(sh[0]) * 0.282095f;
    e += vec3(sh[1]) * (0.488603f * n.y) + vec3(sh[2]) * (0.488603f * n.z) + vec3(sh[3]) * (0.488603f * n.x);
    e += vec3(sh[4]) * (1.092548f * n.x * n.y) + vec3(sh[5]) * (1.092548f * n.y * n.z);
    e += vec3(sh[6]) * (0.315392f * (3.0f * n.z * n.z - 1.0f));
    e += vec3(sh[7]) * (1.092548f * n.x * n.z) + vec3(sh[8]) * (0.546274f * (n.x * n.x - n.y * n.y));
    return max(e, vec3(0.0f));
}

// Texture coordinates of normal n in the irradiance map (the grid of kIrradianceMap* in Shared.h):
// longitude u = atan2(n.x, -n.z) / 2pi + 0.5 and polar angle v = acos(n.y) / pi, as the lat-long
// sky, mapped so that column x's centre is u = x / columns and row y's is v = y / (rows - 1).
// At the poles every column holds the same value; the guard keeps atan2(0, 0) out.
BODHI_FN vec2 irradianceMapUv(vec3 n) {
    float cols = float(kIrradianceMapColumns), rows = float(kIrradianceMapRows);
    float u = abs(n.x) + abs(n.z) > 0.0f ? atan(n.x, -n.z) / (2.0f * kPi) + 0.5f : 0.5f;
    float v = acos(clamp(n.y, -1.0f, 1.0f)) / kPi;
    return vec2((u * cols + 0.5f) / (cols + 1.0f), (v * (rows - 1.0f) + 0.5f) / rows);
}

// The lat-long sky's texture coordinates of unit direction d: u = atan2(d.x, -d.z) / 2pi + 0.5,
// v = acos(d.y) / pi (row 0 up). scene::dirToLatLongUv is this function; the background is read
// with it (u repeating, v clamped), as the path tracer reads the sky for a ray that leaves.
BODHI_FN vec2 latLongUv(vec3 d) {
    float u = abs(d.x) + abs(d.z) > 0.0f ? atan(d.x, -d.z) / (2.0f * kPi) + 0.5f : 0.5f;
    return vec2(u, acos(clamp(d.y, -1.0f, 1.0f)) / kPi);
}

// Texture coordinates of (N.V, roughness) in the environment BRDF table (EnvBrdf.h): texel
// centres at mu, roughness = 0, 1/(size-1), ..., 1.
BODHI_FN vec2 envBrdfUv(float mu, float roughness) {
    float s = float(kEnvBrdfSize);
    return (vec2(clamp(mu, 0.0f, 1.0f), clamp(roughness, 0.0f, 1.0f)) * (s - 1.0f) + 0.5f) / s;
}

// VSM: Chebyshev's one-sided upper bound on P(depth >= t) from the moments (mean, mean^2),
// with the min-variance clamp against acne and linstep light-bleeding reduction.
BODHI_FN float linstep(float lo, float hi, float v) { return clamp((v - lo) / max(hi - lo, 1e-6f), 0.0f, 1.0f); }

BODHI_FN float chebyshevUpperBound(vec2 moments, float t, float minVariance, float bleed) {
    if (t <= moments.x) return 1.0f;
    float variance = max(moments.y - moments.x * moments.x, minVariance);
    float d = t - moments.x;
    // Floored at fp32's smallest normal: EVSM's warps reach e^-42, whose squares can underflow
    // to 0/0 when the variance floor is 0.
    float pMax = variance / max(variance + d * d, 1.2e-38f);
    return linstep(bleed, 1.0f, pMax);
}

// EVSM (Lauritzen & McCool 2008, after Annen et al.'s exponential shadow maps): the depth is
// warped by w+ = exp(c x) and w- = -exp(-c x), x = 2 d - 1, and each warp's two moments are
// filtered and bounded by Chebyshev; the visibility is the smaller bound. Behind a near occluder
// the exponential makes the far occluder's moments negligible: stacked occluders stop bleeding.
// c is clamped to kEvsmMaxExponent so that fp32 holds every sum the filter takes: a second
// moment is at most exp(2c) = e^84, and 32 taps of it sum to e^87.5 < FLT_MAX = e^88.7.
BODHI_CONST(float, kEvsmMaxExponent, 42.0f)
BODHI_FN vec2 evsmWarp(float d, float exponent) {
    float c = clamp(exponent, 0.0f, kEvsmMaxExponent);
    float x = 2.0f * clamp(d, 0.0f, 1.0f) - 1.0f;  // outside the light's range: its end
    return vec2(exp(c * x), -exp(-c * x));
}

// The shadow-map moments of one texel from its normalised linear light depth d and the depth's
// screen derivatives (one function, whichever pass rasterises the depth). shadowFilter
// is quality.shadow_filter's index (0 VSM, 1 EVSM). VSM: (d, d^2 + the variance of a plane over the
// texel footprint, 0.25 (dx^2 + dy^2); Donnelly & Lauritzen), z and w 0. EVSM: (w+, E[w+^2],
// w-, E[w-^2]), the plane's variance carried through each warp's slope 2 c w, and each second
// moment kept at most exp(2c), the largest a warp's square takes over [0, 1].
BODHI_FN vec4 shadowMomentsFromDepth(float d, float dx, float dy, float shadowFilter,
                                     float exponent) {
    float planeVariance = 0.25f * (dx * dx + dy * dy);
    if (shadowFilter < 0.5f) return vec4(d, d * d + planeVariance, 0.0f, 0.0f);
    float c = clamp(exponent, 0.0f, kEvsmMaxExponent);
    vec2 w = evsmWarp(d, c);
    // w^2 (1 + (2c)^2 var): the factor is bounded first (a silhouette's slope may be huge, even
    // infinite), so the product stays finite before the clamp to exp(2c).
    float spread = min(1.0f + 4.0f * c * c * min(planeVariance, 1.0f), 64.0f);
    vec2 m2 = min(w * w * spread, vec2(exp(2.0f * c)));
    return vec4(w.x, m2.x, w.y, m2.y);
}

// Sun visibility at normalised light depth t from filtered moments (the frame block's
// minVariance and bleedReduction; shadowFilter and exponent as for shadowMomentsFromDepth).
// EVSM carries the min-variance clamp into each warp's units through the warp's slope 2 c |w|,
// taken at whichever of t and the filtered mean has the smaller |w|: the same depth tolerance
// against acne as VSM's (where the two meet), and no floor of light in a deep umbra (the slope
// at the receiver alone would leave ~0.11 of light under every occluder).
BODHI_FN float shadowVisibility(vec4 moments, float t, float minVariance, float bleedReduction,
                                float shadowFilter, float exponent) {
    if (shadowFilter < 0.5f)
        return chebyshevUpperBound(vec2(moments), t, minVariance, bleedReduction);
    float c = clamp(exponent, 0.0f, kEvsmMaxExponent);
    vec2 w = evsmWarp(t, c);
    vec2 slopeAt = min(abs(w), abs(vec2(moments.x, moments.z)));
    vec2 s = sqrt(max(minVariance, 0.0f)) * 2.0f * c * slopeAt;  // squared after scaling: finite
    float pos = chebyshevUpperBound(vec2(moments.x, moments.y), w.x, s.x * s.x, bleedReduction);
    float neg = chebyshevUpperBound(vec2(moments.z, moments.w), w.y, s.y * s.y, bleedReduction);
    return min(pos, neg);
}

// The specular lobe of glTF 2.0's metallic-roughness BRDF (its specification, appendix B): a
// microfacet BRDF with the Trowbridge-Reitz (GGX) distribution, the separable Smith masking of
// that distribution and Schlick's Fresnel. The G-buffer's roughness is the GGX alpha: glTF's
// perceptual roughness squared, Bodhi's own materials' roughness as it is.
// Guards (as Filament uses them): clamped dots, N.V = |n.v| + 1e-5f, alpha >= 0.045f, result <= fp16 max.
BODHI_FN float ggxD(float NdotH, float alpha) {
    float a2 = alpha * alpha;
    float d = NdotH * NdotH * (a2 - 1.0f) + 1.0f;  // >= a2 > 0: finite at the peak
    return a2 / (kPi * d * d);
}

BODHI_FN vec3 fresnelSchlick(vec3 f0, float VdotH) {
    float f = pow(1.0f - clamp(VdotH, 0.0f, 1.0f), 5.0f);
    return f0 + (vec3(1.0f) - f0) * f;
}

// G1(l) G1(v) / (4 N.L N.V) with G1(x) = 2 x / (x + sqrt(a2 + (1 - a2) x^2)): the two 2 x
// cancel the denominator, so it stays finite where either cosine is 0.
BODHI_FN float smithGgxVisibility(float NdotL, float NdotV, float alpha) {
    float a2 = alpha * alpha;
    float gl = NdotL + sqrt(a2 + (1.0f - a2) * NdotL * NdotL);
    float gv = NdotV + sqrt(a2 + (1.0f - a2) * NdotV * NdotV);
    return 1.0f / (gl * gv);
}

// A GGX half vector about +Z distributed as D(h) (n.h), from u in [0, 1)^2: cos^2 theta_h =
// (1 - u.x) / (1 + (alpha^2 - 1) u.x), phi = 2 pi u.y.
BODHI_FN vec3 ggxHalfVector(vec2 u, float alpha) {
    float a2 = alpha * alpha;
    float cos2 = (1.0f - u.x) / (1.0f + (a2 - 1.0f) * u.x);
    float c = sqrt(cos2), s = sqrt(max(0.0f, 1.0f - cos2));
    float phi = 2.0f * kPi * u.y;
    return vec3(s * cos(phi), s * sin(phi), c);
}

// Returns the specular BRDF times N.L (the cosine is folded in so callers multiply by radiance).
BODHI_FN vec3 cookTorrance(vec3 n, vec3 v, vec3 l, float roughness, vec3 f0) {
    float a = max(roughness, kMinRoughness);
    vec3 h = normalize(v + l);
    float NdotL = clamp(dot(n, l), 0.0f, 1.0f);
    float NdotV = abs(dot(n, v)) + kMinNdotV;
    float NdotH = clamp(dot(n, h), 0.0f, 1.0f);
    float VdotH = clamp(dot(v, h), 0.0f, 1.0f);
    float D = ggxD(NdotH, a);
    float V = smithGgxVisibility(NdotL, NdotV, a);
    vec3 F = fresnelSchlick(f0, VdotH);
    return min(F * (D * V * NdotL), vec3(kHalfMax));
}

// The unit direction through point st (in [0, 1]^2, t = 0 the first row) of cube face `face`
// (0..5 = +X, -X, +Y, -Y, +Z, -Z), OpenGL's cube-map convention (its specification, table 8.19).
BODHI_FN vec3 cubeFaceDirection(int face, vec2 st) {
    float a = 2.0f * st.x - 1.0f, b = 2.0f * st.y - 1.0f;
    vec3 d = vec3(-a, -b, -1.0f);
    if (face == 0) d = vec3(1.0f, -b, -a);
    if (face == 1) d = vec3(-1.0f, -b, a);
    if (face == 2) d = vec3(a, 1.0f, b);
    if (face == 3) d = vec3(a, -1.0f, -b);
    if (face == 4) d = vec3(a, -b, 1.0f);
    return normalize(d);
}

// An orthonormal basis (t, b, n) about unit n without a branch that flips (Duff et al. 2017).
BODHI_FN void basisAbout(vec3 n, BODHI_OUT(vec3) t, BODHI_OUT(vec3) b) {
    float sgn = n.z >= 0.0f ? 1.0f : -1.0f;
    float a = -1.0f / (sgn + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0f + sgn * n.x * n.x * a, sgn * c, -sgn * n.x);
    b = vec3(c, sgn + n.y * n.y * a, -n.y);
}

// The reflection's sky cube: level k of kSpecularCubeLevels holds the sky over the GGX lobe of
// alpha k / (kSpecularCubeLevels - 1) (sky_prefilter.comp), so a pixel of alpha a reads level
// a (levels - 1), between two lobes' levels where it falls between them.
BODHI_CONST(int, kSpecularCubeLevels, 6)
BODHI_FN float specularCubeAlpha(float level) { return level / float(kSpecularCubeLevels - 1); }
BODHI_FN float specularCubeLod(float alpha) {
    return clamp(alpha, 0.0f, 1.0f) * float(kSpecularCubeLevels - 1);
}

// Parallax offset limiting: the UV step h * V.xy / V.z diverges as V.z -> 0 (grazing). Dividing by
// max(V.z, kMinParallaxViewZ) bounds the ray's UV extent to scale / kMinParallaxViewZ.
BODHI_FN vec2 parallaxRayUv(vec3 viewTs, float scale) {
    return vec2(viewTs) / max(viewTs.z, kMinParallaxViewZ) * scale;
}

// Relief mapping fades out as a pixel's footprint grows past kParallaxFadeStart height-map texels
// (along its longer axis) and is off past kParallaxFadeEnd: a ray march at one sample a pixel over a
// height field with several features under the pixel jumps between them from pixel to pixel and
// frame to frame (the distant ground's shimmer), and its shift is far below a pixel there anyway.
BODHI_CONST(float, kParallaxFadeStart, 1.0f)
BODHI_CONST(float, kParallaxFadeEnd, 4.0f)
BODHI_FN float parallaxFade(float texelsPerPixel) {
    return 1.0f - smoothstep(kParallaxFadeStart, kParallaxFadeEnd, texelsPerPixel);
}

// Expected occlusion of one SSAO kernel sample against an occluder at x = distance / radius: the
// probability that a sample of ssaoKernel() (length u * (0.1 + 0.9 t^2), u and t uniform) lies
// beyond it, P = integral over t of max(0, 1 - x / (0.1 + 0.9 t^2)), in closed form. 1 at 0, 0
// at 1. The ray-traced AO truth weights its hits by it, and GTAO weights its horizons by it.
BODHI_FN float ssaoKernelFalloff(float x) {
    if (x <= 0.0f) return 1.0f;
    if (x >= 1.0f) return 0.0f;
    float t0 = x <= 0.1f ? 0.0f : sqrt((x - 0.1f) / 0.9f);
    return max((1.0f - t0) - x * (10.0f / 3.0f) * (atan(3.0f) - atan(3.0f * t0)), 0.0f);
}

// GTAO's visibility of one slice (Jimenez et al. 2016, eq. 10): the cosine-weighted integral
// over the arc between horizon angles h0 <= h1 (from the view vector) for a normal at angle n
// in the slice plane, times the projected normal's length.
BODHI_FN float gtaoSliceVisibility(float h0, float h1, float n, float projectedNormalLength) {
    float cosN = cos(n), sinN = sin(n);
    h0 = n + clamp(h0 - n, -0.5f * kPi, 0.5f * kPi);
    h1 = n + clamp(h1 - n, -0.5f * kPi, 0.5f * kPi);
    float a0 = (cosN + 2.0f * h0 * sinN - cos(2.0f * h0 - n)) * 0.25f;
    float a1 = (cosN + 2.0f * h1 * sinN - cos(2.0f * h1 - n)) * 0.25f;
    return projectedNormalLength * (a0 + a1);
}

// Where a world position falls in the sky-occlusion map of one direction: an orthographic view
// from the bounding sphere's side towards the sky (`dir`), looking back through the scene. xy:
// map uv in [0, 1] across the sphere; z: depth in [0, 1] from the sphere's sky-side tangent plane
// (0) to the far one (1), so a point sees the sky along dir when no surface has a smaller depth.
BODHI_FN vec3 skyMapCoord(vec3 world, vec4 centreRadius, vec3 dir, vec3 tangent, vec3 bitangent) {
    vec3 q = (world - vec3(centreRadius)) / centreRadius.w;
    return vec3(dot(q, tangent) * 0.5f + 0.5f, dot(q, bitangent) * 0.5f + 0.5f,
                (1.0f - dot(q, dir)) * 0.5f);
}

// The cosine power of the reflection lobe sky occlusion weighs its directions by: a GGX lobe of
// alpha m about the half vector is roughly Phong's (2 / m^2 - 2) there, a quarter of
// it about the reflected ray; at most kMaxSkyLobe (a lobe no narrower than the directions' own
// spacing, about 25 degrees for 64), at least 1.
BODHI_CONST(float, kMaxSkyLobe, 24.0f)
BODHI_FN float skyLobeExponent(float roughness) {
    float m = max(roughness, kMinRoughness);
    return clamp((2.0f / (m * m) - 2.0f) * 0.25f, 1.0f, kMaxSkyLobe);
}

// Smooth inverse-square falloff windowed to zero at the light's range (Karis 2013).
BODHI_FN float pointLightFalloff(float dist, float range) {
    float x = dist / range;
    float w = clamp(1.0f - x * x * x * x, 0.0f, 1.0f);
    return w * w / (dist * dist + 0.01f);
}

BODHI_FN vec3 acesFilm(vec3 x) {
    // Narkowicz's fit of the ACES reference rendering transform.
    return clamp((x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f), 0.0f, 1.0f);
}

// Rec. 709 luminance of linear RGB.
BODHI_FN float luminance(vec3 c) { return dot(c, vec3(0.2126f, 0.7152f, 0.0722f)); }

// The display transform of the final image (post_grade.glsl, and the path-traced truth): exposure,
// ACES, then a mild grade (saturation 1.08, contrast 1.05 about mid-grey). Output linear 0..1.
BODHI_FN vec3 toneMapGrade(vec3 hdr, float exposure) {
    vec3 c = acesFilm(max(hdr, vec3(0.0f)) * exposure);
    float l = luminance(c);
    c = mix(vec3(l), c, 1.08f);
    return clamp((c - 0.5f) * 1.05f + 0.5f, 0.0f, 1.0f);
}

BODHI_FN float linearToSrgb(float c) {
    return c <= 0.0031308f ? 12.92f * c : 1.055f * pow(c, 1.0f / 2.4f) - 0.055f;
}
// Its inverse: an sRGB-encoded value in [0, 1] to linear.
BODHI_FN float srgbToLinear(float c) {
    return c <= 0.04045f ? c / 12.92f : pow((c + 0.055f) / 1.055f, 2.4f);
}

#ifdef __cplusplus
}  // namespace bodhi::gpu
#endif
