// Stage 5, diffuse. Reads: depth, normals, albedo. Writes: diffuse albedo (base colour less its
// metallic part) x SH9 sky irradiance / pi, the
// ambient diffuse radiance (linear HDR, before exposure).
vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(0.0, 0.0, 0.0, 1.0);
    vec3 n = texelFetch(tNormals, px, 0).xyz;
    vec3 albedo, f0;
    gbufferAlbedo(tAlbedo, px, albedo, f0);
    vec4 sh[9];
    for (int i = 0; i < 9; ++i) sh[i] = u.sh[i];
    vec3 e = shIrradiance(sh, n) * u.skyIntensity;
    return vec4(scrub(albedo * e / kPi), 1.0);
}
BODHI_PASS_MAIN(shade)
