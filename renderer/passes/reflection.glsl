// Stage 7, reflection. Reads: depth, normals, albedo (F0 from decodeSpecular), sky cube, the sky
// occlusion, the environment BRDF table. Writes: the sky's light reflected by the specular lobe
// by the split sum: the sky about the mirror direction over the GGX lobe of the pixel's roughness
// (the prefiltered cube's levels, sky_prefilter.comp), times
// the lobe's directional albedo F0 A + B (EnvBrdf.h, the integral of the shared cookTorrance),
// times the share of the lobe's sky the scene lets through (sky_occlusion.glsl's alpha).
vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(0.0, 0.0, 0.0, 1.0);
    vec4 nr = texelFetch(tNormals, px, 0);
    vec3 world = worldFromDepth(px, depth);
    vec3 v = normalize(u.eyePos.xyz - world);
    vec3 r = reflect(-v, nr.xyz);
    vec3 env = skyOverLobe(tSky, r, nr.w) * texelFetch(tSkyOcclusion, px, 0).a;
    vec3 diffuse, f0;
    gbufferAlbedo(tAlbedo, px, diffuse, f0);
    vec2 ab = envBrdf(tEnvBrdf, abs(dot(nr.xyz, v)), nr.w);
    return vec4(scrub(env * (f0 * ab.x + ab.y)), 1.0);
}
BODHI_PASS_MAIN(shade)
