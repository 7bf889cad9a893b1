// GLSL-only helpers prepended (after Shared.h and ShadingMath.h) to every shader.
layout(std140, binding = kUboFrame) uniform FrameBlock { FrameUniforms u; };
layout(std140, binding = kUboSkyOcclusion) uniform SkyOcclusionBlock { SkyOcclusionUniforms so; };
// Sky occlusion is traced at one pixel in skyTraceScale() x skyTraceScale() rendered ones.
int skyTraceScale() { return int(so.grid.x); }

// Screen passes are written once as `vec4 shade(ivec2 px)` and built either as a compute shader
// (BODHI_COMPUTE) or as a full-screen fragment shader, so the two can be timed against each other.
// BODHI_FLIP_OUT writes rows top-down (what encoders want) so readback needs no CPU flip; only
// the output-size passes (final, view) flip, so the fragment flip takes the output height.
#ifdef BODHI_COMPUTE
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(binding = kImgOut, BODHI_OUT_FORMAT) uniform writeonly image2D uOut;
#define BODHI_PASS_MAIN(fn)                                                    \
    void main() {                                                              \
        ivec2 px = ivec2(gl_GlobalInvocationID.xy);                            \
        ivec2 size = imageSize(uOut);                                          \
        if (px.x >= size.x || px.y >= size.y) return;                          \
        ivec2 dst = px;                                                        \
        BODHI_FLIP_DST                                                         \
        imageStore(uOut, dst, fn(px));                                         \
    }
#ifdef BODHI_FLIP_OUT
#define BODHI_FLIP_DST dst.y = size.y - 1 - px.y;
#else
#define BODHI_FLIP_DST
#endif
#elif defined(BODHI_FRAGMENT)
layout(location = 0) out vec4 oColor;
#define BODHI_PASS_MAIN(fn)                                                    \
    void main() {                                                              \
        ivec2 px = ivec2(gl_FragCoord.xy);                                     \
        BODHI_FLIP_SRC                                                         \
        oColor = fn(px);                                                       \
    }
#ifdef BODHI_FLIP_OUT
#define BODHI_FLIP_SRC px.y = int(u.outputSize.y + 0.5) - 1 - px.y;
#else
#define BODHI_FLIP_SRC
#endif
#endif

// The output-size passes (final, view) at quality.supersample = k: `result` = the mean of the
// vec3 fn(q) over the k x k rendered pixels q under output pixel px. Both average display-linear
// colour and apply the sRGB curve after (srgbPixel): a box filter of light, not of code values.
#define BODHI_SUPERSAMPLE_MEAN(fn, px, result)                                      \
    {                                                                               \
        int k_ = int(u.supersample + 0.5);                                          \
        result = vec3(0.0);                                                         \
        for (int j_ = 0; j_ < k_; ++j_)                                             \
            for (int i_ = 0; i_ < k_; ++i_) result += fn(px * k_ + ivec2(i_, j_)); \
        result /= float(k_ * k_);                                                   \
    }
vec4 srgbPixel(vec3 c) { return vec4(linearToSrgb(c.r), linearToSrgb(c.g), linearToSrgb(c.b), 1.0); }

vec3 worldFromDepth(ivec2 px, float depth) {
    vec2 ndc = (vec2(px) + 0.5) * u.viewport.zw * 2.0 - 1.0;
    vec4 w = u.invViewProj * vec4(ndc, depth * 2.0 - 1.0, 1.0);
    return w.xyz / w.w;
}

vec3 viewFromDepth(vec2 uv, float depth) {
    vec4 v = u.invProj * vec4(uv * 2.0 - 1.0, depth * 2.0 - 1.0, 1.0);
    return v.xyz / v.w;
}

float linearViewDepth(float depth) { return linearDepthFromWindow(depth, u.nearPlane, u.farPlane); }

// NaN/Inf never leave a pass: one NaN would spread through every later kernel.
vec3 scrub(vec3 c) {
    bvec3 bad = bvec3(isnan(c.x) || isinf(c.x), isnan(c.y) || isinf(c.y), isnan(c.z) || isinf(c.z));
    return clamp(mix(c, vec3(0.0), bad), vec3(0.0), vec3(kHalfMax));
}

bool isSky(float depth) { return depth >= 1.0; }

// Every buffer a pass may read, at a fixed unit from Shared.h (unused ones cost nothing).
layout(binding = kTexDepth) uniform sampler2D tDepth;
layout(binding = kTexNormals) uniform sampler2D tNormals;
layout(binding = kTexAlbedo) uniform sampler2D tAlbedo;
layout(binding = kTexShadowMoments) uniform sampler2D tMoments;
layout(binding = kTexShadow) uniform sampler2D tShadow;
layout(binding = kTexSky) uniform samplerCube tSky;
layout(binding = kTexSsao) uniform sampler2D tSsao;
layout(binding = kTexDiffuse) uniform sampler2D tDiffuse;
layout(binding = kTexSpecular) uniform sampler2D tSpecular;
layout(binding = kTexReflection) uniform sampler2D tReflection;
layout(binding = kTexComposite) uniform sampler2D tComposite;
layout(binding = kTexNoise) uniform sampler2D tNoise;
layout(binding = kTexInput) uniform sampler2D tInput;
layout(binding = kTexEmissive) uniform sampler2D tEmissive;
layout(binding = kTexIrradiance) uniform sampler2D tIrradiance;
layout(binding = kTexSkyVisibility) uniform sampler2DArrayShadow tSkyVisibility;
layout(binding = kTexSkyOcclusion) uniform sampler2D tSkyOcclusion;
layout(binding = kTexSkyBackground) uniform sampler2D tSkyBackground;
layout(binding = kTexEnvBrdf) uniform sampler2D tEnvBrdf;

// The G-buffer's albedo target as shading wants it: diffuse albedo and F0 (decodeSpecular()).
// The sampler is an argument so each pass names what it reads (tests/renderer/FrameGraphTest).
void gbufferAlbedo(sampler2D albedo, ivec2 px, out vec3 diffuse, out vec3 f0) {
    vec4 a = texelFetch(albedo, px, 0);
    decodeSpecular(a.rgb, a.a, diffuse, f0);
}
// Emitted radiance (rgb) and material occlusion (a) of a pixel: (0, 1) for a scene without them,
// whose G-buffer has no such target (FrameUniforms::material.x).
vec4 gbufferEmissive(sampler2D emissive, ivec2 px) {
    return u.material.x > 0.5 ? texelFetch(emissive, px, 0) : vec4(0.0, 0.0, 0.0, 1.0);
}

// Sky irradiance E(n) from the irradiance map (lod 0: the one level, and no derivatives needed).
vec3 skyIrradiance(sampler2D map, vec3 n) { return textureLod(map, irradianceMapUv(n), 0.0).rgb; }

// The sky seen behind geometry, from the lat-long map at its own resolution (one bilinear fetch,
// as the path tracer reads it: a cube resampled from it would filter it twice).
vec3 skyBackground(sampler2D latLong, vec3 dir) {
    return textureLod(latLong, latLongUv(normalize(dir)), 0.0).rgb * u.skyIntensity;
}

// The split-sum environment BRDF (A, B) at N.V = mu: the specular lobe's directional albedo is
// F0 A + B (EnvBrdf.h).
vec2 envBrdf(sampler2D table, float mu, float roughness) {
    return textureLod(table, envBrdfUv(mu, roughness), 0.0).rg;
}

// The sky over the GGX lobe of `alpha` about `dir` (the prefiltered cube, sky_prefilter.comp).
vec3 skyOverLobe(samplerCube cube, vec3 dir, float alpha) {
    return textureLod(cube, dir, specularCubeLod(alpha)).rgb * u.skyIntensity;
}
