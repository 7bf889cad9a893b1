// Stage 5, diffuse. Reads: depth, normals, albedo, the sky's irradiance map, the sky occlusion.
// Writes: diffuse albedo (base colour less its metallic part) x sky irradiance / pi x the share
// of it the scene lets through (sky_occlusion.glsl), the ambient diffuse radiance (linear HDR,
// before exposure). The map is the brute-force cosine convolution of the sky, not
// SH9, which rings on a sharp horizon (docs/accuracy.md, "SH diffuse").
vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(0.0, 0.0, 0.0, 1.0);
    vec3 n = texelFetch(tNormals, px, 0).xyz;
    vec3 albedo, f0;
    gbufferAlbedo(tAlbedo, px, albedo, f0);
    vec3 e = skyIrradiance(tIrradiance, n) * u.skyIntensity * texelFetch(tSkyOcclusion, px, 0).rgb;
    return vec4(scrub(albedo * e / kPi), 1.0);
}
BODHI_PASS_MAIN(shade)
