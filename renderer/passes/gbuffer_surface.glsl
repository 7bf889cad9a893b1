// The G-buffer's material evaluation, shared by the hardware path (gbuffer.frag, derivatives from
// dFdx/dFdy) and the compute resolve (gbuffer_resolve.comp, analytic derivatives), so that both
// write the same G-buffer. Reads the material block and textures bound by SceneGpu::bindMaterial.
// Writes: normals (xyz world normal after normal + relief mapping, w roughness) and albedo (rgb
// linear albedo, a F0).
layout(std140, binding = kUboMaterial) uniform MaterialBlock { MaterialUniforms m; };
layout(binding = kTexMatAlbedo) uniform sampler2D tMatAlbedo;
layout(binding = kTexMatNormal) uniform sampler2D tMatNormal;
layout(binding = kTexMatHeight) uniform sampler2D tMatHeight;

struct SurfaceIn {
    vec3 world;    // position
    vec3 normal;   // interpolated vertex normal (not normalised)
    vec4 tangent;  // xyz interpolated tangent, w handedness
    vec2 uv;       // texture coordinate before the material's uv scale
    vec2 duvdx;    // its screen-space derivatives (per pixel)
    vec2 duvdy;
    bool front;    // seen from its front side
};

// Lookups after relief mapping: the fragment path keeps the hardware's implicit derivatives of the
// shifted UV (as the seed did); compute has none, so it passes the surface's own derivatives.
#ifdef BODHI_COMPUTE_RESOLVE
#define SURFACE_TEXTURE(t, uv) textureGrad(t, uv, dx, dy)
#else
#define SURFACE_TEXTURE(t, uv) texture(t, uv)
#endif

// Relief mapping: linear search along the view ray in tangent space, then binary refinement.
// The ray's UV extent is bounded by parallaxRayUv() (offset limiting), so grazing views stay sane.
vec2 reliefUv(vec2 uv, vec3 viewTs, vec2 dx, vec2 dy) {
    vec2 ray = parallaxRayUv(viewTs, u.postParams.z);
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

void shadeSurface(SurfaceIn s, out vec4 oNormal, out vec4 oAlbedo) {
    vec3 n = normalize(s.normal);
    vec3 t = s.tangent.xyz - n * dot(n, s.tangent.xyz);
    t = dot(t, t) > 1e-12 ? normalize(t) : vec3(1.0, 0.0, 0.0);
    vec3 b = cross(n, t) * (s.tangent.w < 0.0 ? -1.0 : 1.0);
    mat3 tbn = mat3(t, b, n);
    vec2 uv = s.uv * m.params2.x;
    vec2 dx = s.duvdx * m.params2.x, dy = s.duvdy * m.params2.x;

    bool hasHeight = m.params.w > 0.5;
    float height = 1.0;
    if (hasHeight) {
        if (u.postParams.y > 0.5) {
            vec3 viewTs = normalize(transpose(tbn) * (u.eyePos.xyz - s.world));
            uv = reliefUv(uv, viewTs, dx, dy);
        }
        height = SURFACE_TEXTURE(tMatHeight, uv).r;
    }
    vec3 albedo = m.baseColor.rgb;
    if (m.params.y > 0.5) albedo *= SURFACE_TEXTURE(tMatAlbedo, uv).rgb;  // sRGB: linear here
    vec3 nw = n;
    if (m.params.z > 0.5) {
        vec3 nt = SURFACE_TEXTURE(tMatNormal, uv).xyz * 2.0 - 1.0;
        nw = normalize(tbn * nt);
    }
    if (!s.front) nw = -nw;
    // Roughness from the height/cavity map: crevices (low height) are rougher.
    float rough = clamp(m.params.x + m.params2.y * (1.0 - height), kMinRoughness, 1.0);
    oNormal = vec4(nw, rough);
    oAlbedo = vec4(clamp(albedo, 0.0, 1.0), m.params2.z);
}
