// The G-buffer's material evaluation, shared by the hardware path (gbuffer.frag, derivatives from
// dFdx/dFdy) and the compute resolve (gbuffer_resolve.comp, analytic derivatives), so that both
// write the same G-buffer; the alpha test (surfaceAlpha, alphaCovers) is shared by those and by
// both shadow-map paths. Reads the material block and textures bound by SceneGpu::bindMaterial.
// Writes: normals (xyz world normal after normal + relief mapping, w roughness), albedo (rgb base
// colour, a encodeSpecular(metallic, F0)) and, where the scene has any, emissive (rgb radiance,
// a the material's ambient occlusion).
//
// glTF 2.0 metallic-roughness beside Bodhi's height-map roughness: base colour factor x texture x
// COLOR_0; roughness factor x texture G and metallic factor x texture B; normal texture with its
// scale; occlusion (R) with its strength; emissive factor x texture; KHR_texture_transform per
// texture (applied after Bodhi's uv scale and relief shift).
layout(std140, binding = kUboMaterial) uniform MaterialBlock { MaterialUniforms m; };
layout(binding = kTexMatAlbedo) uniform sampler2D tMatAlbedo;
layout(binding = kTexMatNormal) uniform sampler2D tMatNormal;
layout(binding = kTexMatHeight) uniform sampler2D tMatHeight;
layout(binding = kTexMatMetalRough) uniform sampler2D tMatMetalRough;
layout(binding = kTexMatOcclusion) uniform sampler2D tMatOcclusion;
layout(binding = kTexMatEmissive) uniform sampler2D tMatEmissive;

// Rows of MaterialUniforms::uvTransform, per texture.
const int kUvAlbedo = 0, kUvNormal = 1, kUvMetalRough = 2, kUvOcclusion = 3, kUvEmissive = 4;

struct SurfaceIn {
    vec3 world;    // position
    vec3 normal;   // interpolated vertex normal (not normalised)
    vec4 tangent;  // xyz interpolated tangent, w handedness
    vec2 uv;       // texture coordinate before the material's uv scale
    vec2 duvdx;    // its screen-space derivatives (per pixel)
    vec2 duvdy;
    bool front;    // seen from its front side
    vec4 color;    // interpolated COLOR_0 (white without)
};

vec2 texUv(int t, vec2 uv) {
    vec3 h = vec3(uv, 1.0);
    return vec2(dot(m.uvTransform[2 * t].xyz, h), dot(m.uvTransform[2 * t + 1].xyz, h));
}
vec2 texDuv(int t, vec2 d) {
    return vec2(dot(m.uvTransform[2 * t].xy, d), dot(m.uvTransform[2 * t + 1].xy, d));
}

// Lookups after relief mapping take the derivatives of the shifted UV: the fragment path the
// hardware's implicit ones (as the seed did), the compute resolve those of shadeSurfaceAt's
// `lookDx`/`lookDy` (the surface's own plus the relief shift's across the pixel's 2x2 quad, as a
// fragment shader's fine derivatives see it; see gbuffer_resolve.comp). Where the shift jumps (a
// relief step) the lookup is wider: the same pre-filter of the step in both paths.
// Both read u.material.y levels sharper (the frame's texture LOD bias: FrameUniforms::material):
// the fragment path as texture()'s bias, the compute one by scaling its gradients. Stages that
// include this file for the alpha test alone (shadow maps, the visibility raster) never shade.
#if defined(BODHI_COMPUTE_RESOLVE)
#define SURFACE_TEXTURE(tex, t, uv)                                             \
    textureGrad(tex, texUv(t, uv), texDuv(t, lookDx) * exp2(u.material.y), \
                texDuv(t, lookDy) * exp2(u.material.y))
#elif defined(BODHI_GBUFFER_FRAGMENT)
// Without a bias the plain lookup: Mesa's llvmpipe filters a biased one differently even at 0.
#define SURFACE_TEXTURE(tex, t, uv) \
    (u.material.y != 0.0 ? texture(tex, texUv(t, uv), u.material.y) : texture(tex, texUv(t, uv)))
#else
#define SURFACE_TEXTURE(tex, t, uv) texture(tex, texUv(t, uv))
#endif

// Coverage opacity at (unscaled) `uv`: base colour factor x texture alpha x COLOR_0 alpha. Explicit
// derivatives in every path (no relief shift: glTF materials have no height map), so the
// fragment, compute and shadow paths cut out the same texels.
float surfaceAlpha(vec2 uv, vec2 duvdx, vec2 duvdy, vec4 color) {
    float a = m.baseColor.a * (m.alpha.z > 0.5 ? color.a : 1.0);
    if (m.params.y > 0.5) {
        float s = m.params2.x;
        a *= textureGrad(tMatAlbedo, texUv(kUvAlbedo, uv * s), texDuv(kUvAlbedo, duvdx * s),
                         texDuv(kUvAlbedo, duvdy * s)).a;
    }
    return a;
}

// Whether a pixel of opacity `alpha` is drawn: MASK cuts at alphaCutoff; BLEND is approximated
// by ordered-dither coverage (a 4x4 Bayer threshold per pixel; see README): a deferred G-buffer
// holds one surface a pixel, and the shadow map's filtering turns the dither into a partial
// shadow.
bool alphaCovers(float alpha, ivec2 px) {
    int mode = int(m.alpha.x);
    if (mode == kAlphaMask) return alpha >= m.alpha.y;
    if (mode == kAlphaBlend) {
        const int bayer[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
        ivec2 q = px & 3;
        return alpha > (float(bayer[q.y * 4 + q.x]) + 0.5) / 16.0;
    }
    return true;
}

// Relief mapping: linear search along the view ray in tangent space, then binary refinement.
// The ray's UV extent is bounded by parallaxRayUv() (offset limiting), so grazing views stay sane.
vec2 reliefUv(vec2 uv, vec3 viewTs, vec2 dx, vec2 dy, float fade) {
    vec2 ray = parallaxRayUv(viewTs, u.parallaxScale) * fade;
    const int kLinear = 16;
    float depthStep = 1.0 / float(kLinear);
    float d = 0.0;
    for (int i = 0; i < kLinear; ++i) {
        float h = 1.0 - textureGrad(tMatHeight, uv - ray * d, dx, dy).r;  // depth below surface
        if (d >= h) break;
        d += depthStep;
    }
    float lo = max(d - depthStep, 0.0), hi = d;
    for (int i = 0; i < 6; ++i) {
        float mid = 0.5 * (lo + hi);
        float h = 1.0 - textureGrad(tMatHeight, uv - ray * mid, dx, dy).r;
        if (mid >= h) hi = mid; else lo = mid;
    }
    return uv - ray * hi;
}

// The surface's tangent frame (columns tangent, bitangent, normal), orthonormalised.
mat3 surfaceTbn(SurfaceIn s) {
    vec3 n = normalize(s.normal);
    vec3 t = s.tangent.xyz - n * dot(n, s.tangent.xyz);
    t = dot(t, t) > 1e-12 ? normalize(t) : vec3(1.0, 0.0, 0.0);
    vec3 b = cross(n, t) * (s.tangent.w < 0.0 ? -1.0 : 1.0);
    return mat3(t, b, n);
}

// Whether the material's lookups are shifted by relief mapping (uniform across a draw/dispatch).
bool surfaceHasRelief() { return m.params.w > 0.5 && u.parallaxOn > 0.5; }

// The UV the material's textures are read at (before KHR_texture_transform): the surface's UV
// times the material's uv scale, shifted by relief mapping where the material has a height map.
vec2 surfaceUv(SurfaceIn s) {
    vec2 uv = s.uv * m.params2.x;
    if (!surfaceHasRelief()) return uv;
    vec2 dx = s.duvdx * m.params2.x, dy = s.duvdy * m.params2.x;
    // quality.parallax_fade: off by default (the fade costs ~0.04 SSIM against the path-traced
    // truth at 320x180-640x360: the truth keeps the relief at every distance).
    float fade = 1.0;
    if (u.parallaxFadeOn > 0.5) {
        vec2 texels = vec2(textureSize(tMatHeight, 0));
        fade = parallaxFade(max(length(dx * texels), length(dy * texels)));
        if (fade <= 0.0) return uv;
    }
    vec3 viewTs = normalize(transpose(surfaceTbn(s)) * (u.eyePos.xyz - s.world));
    return reliefUv(uv, viewTs, dx, dy, fade);
}

// The G-buffer texels of surface `s` with its textures read at `uv` (surfaceUv(s)); `lookDx`
// and `lookDy` are that UV's screen derivatives, used by the compute resolve's lookups.
void shadeSurfaceAt(SurfaceIn s, vec2 uv, vec2 lookDx, vec2 lookDy, out vec4 oNormal,
                    out vec4 oAlbedo, out vec4 oEmissive) {
    mat3 tbn = surfaceTbn(s);
    vec3 n = tbn[2];
    bool hasHeight = m.params.w > 0.5;
    float height = 1.0;
    if (hasHeight) height = SURFACE_TEXTURE(tMatHeight, kUvAlbedo, uv).r;
    vec3 base = m.baseColor.rgb;
    if (m.params.y > 0.5) base *= SURFACE_TEXTURE(tMatAlbedo, kUvAlbedo, uv).rgb;  // sRGB: linear
    if (m.alpha.z > 0.5) base *= s.color.rgb;
    vec3 nw = n;
    if (m.params.z > 0.5) {
        vec3 nt = SURFACE_TEXTURE(tMatNormal, kUvNormal, uv).xyz * 2.0 - 1.0;
        nt.xy *= m.params2.w;  // glTF normalTexture.scale
        nw = normalize(tbn * nt);
    }
    // A back face seen (double-sided, or Bodhi's scans) shades with the normal towards the eye.
    // Which side is "back" is taken from the vertex normal as well as the winding: a scan's
    // inconsistently wound triangle (1898 of the dragon's 202k) is back-facing by its winding
    // while its vertex normals face the eye, and flipping it drew a dark pixel on the surface.
    vec3 toEye = normalize(u.eyePos.xyz - s.world);
    if (!s.front && dot(n, toEye) < 0.0) nw = -nw;
    // A shading normal facing away from the eye (interpolated normals at silhouettes, normal
    // maps at grazing angles) is bent back to just above the horizon: lit from behind it would
    // otherwise shade as a black single pixel.
    float nv = dot(nw, toEye);
    if (nv < kMinShadingNdotV) nw = normalize(nw + toEye * (kMinShadingNdotV - nv));
    float rough = m.params.x, metallic = m.metal.x;
    if (m.metal.y > 0.5) {
        vec4 mr = SURFACE_TEXTURE(tMatMetalRough, kUvMetalRough, uv);
        rough *= mr.g;
        metallic *= mr.b;
    }
    // glTF's roughness is perceptual (the GGX alpha is its square); Bodhi's own materials give
    // the alpha itself.
    if (m.alpha.w > 0.5) rough *= rough;
    // Roughness from the height/cavity map: crevices (low height) are rougher.
    rough = clamp(rough + m.params2.y * (1.0 - height), kMinRoughness, 1.0);
    oNormal = vec4(nw, rough);
    oAlbedo = vec4(clamp(base, 0.0, 1.0), encodeSpecular(metallic, m.params2.z));
    float occlusion = 1.0;
    if (m.metal.z > 0.5)
        occlusion = 1.0 + m.metal.w * (SURFACE_TEXTURE(tMatOcclusion, kUvOcclusion, uv).r - 1.0);
    vec3 emissive = m.emissive.rgb;
    if (m.emissive.w > 0.5) emissive *= SURFACE_TEXTURE(tMatEmissive, kUvEmissive, uv).rgb;
    oEmissive = vec4(min(emissive, vec3(kHalfMax)), occlusion);
}

void shadeSurface(SurfaceIn s, out vec4 oNormal, out vec4 oAlbedo, out vec4 oEmissive) {
    shadeSurfaceAt(s, surfaceUv(s), s.duvdx * m.params2.x, s.duvdy * m.params2.x, oNormal,
                   oAlbedo, oEmissive);
}
