// G-buffer fragment stage. Writes: normals (xyz world normal after normal + relief mapping,
// w roughness) and albedo (rgb linear albedo, a F0). Depth goes to D24S8.
layout(std140, binding = kUboMaterial) uniform MaterialBlock { MaterialUniforms m; };
layout(binding = kTexMatAlbedo) uniform sampler2D tMatAlbedo;
layout(binding = kTexMatNormal) uniform sampler2D tMatNormal;
layout(binding = kTexMatHeight) uniform sampler2D tMatHeight;

in vec3 vWorld;
in vec3 vNormal;
in vec4 vTangent;
in vec2 vUv;

layout(location = 0) out vec4 oNormal;
layout(location = 1) out vec4 oAlbedo;

// Relief mapping: linear search along the view ray in tangent space, then binary refinement.
// The ray's UV extent is bounded by parallaxRayUv() (offset limiting), so grazing views stay sane.
vec2 reliefUv(vec2 uv, vec3 viewTs) {
    vec2 ray = parallaxRayUv(viewTs, u.postParams.z);
    const int kLinear = 16;
    float depthStep = 1.0 / float(kLinear);
    float d = 0.0;
    vec2 dx = dFdx(uv), dy = dFdy(uv);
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

void main() {
    vec3 n = normalize(vNormal);
    vec3 t = vTangent.xyz - n * dot(n, vTangent.xyz);
    t = dot(t, t) > 1e-12 ? normalize(t) : vec3(1.0, 0.0, 0.0);
    vec3 b = cross(n, t) * (vTangent.w < 0.0 ? -1.0 : 1.0);
    mat3 tbn = mat3(t, b, n);
    vec2 uv = vUv * m.params2.x;

    bool hasHeight = m.params.w > 0.5;
    float height = 1.0;
    if (hasHeight) {
        if (u.postParams.y > 0.5) {
            vec3 viewTs = normalize(transpose(tbn) * (u.eyePos.xyz - vWorld));
            uv = reliefUv(uv, viewTs);
        }
        height = texture(tMatHeight, uv).r;
    }
    vec3 albedo = m.baseColor.rgb;
    if (m.params.y > 0.5) albedo *= texture(tMatAlbedo, uv).rgb;  // sRGB texture: linear here
    vec3 nw = n;
    if (m.params.z > 0.5) {
        vec3 nt = texture(tMatNormal, uv).xyz * 2.0 - 1.0;
        nw = normalize(tbn * nt);
    }
    if (!gl_FrontFacing) nw = -nw;
    // Roughness from the height/cavity map: crevices (low height) are rougher.
    float rough = clamp(m.params.x + m.params2.y * (1.0 - height), kMinRoughness, 1.0);
    oNormal = vec4(nw, rough);
    oAlbedo = vec4(clamp(albedo, 0.0, 1.0), m.params2.z);
}
