// Stage 7, reflection. Reads: depth, normals, albedo (F0 from decodeSpecular), sky cube, the sky
// occlusion. Writes: the sky reflected about the normal, blurred by roughness (cube mip),
// weighted by Schlick Fresnel, times the share of the reflection lobe's sky the scene lets
// through (sky_occlusion.glsl's alpha).
vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(0.0, 0.0, 0.0, 1.0);
    vec4 nr = texelFetch(tNormals, px, 0);
    vec3 world = worldFromDepth(px, depth);
    vec3 v = normalize(u.eyePos.xyz - world);
    vec3 r = reflect(-v, nr.xyz);
    float levels = float(textureQueryLevels(tSky));
    vec3 env = skyRadiance(r, nr.w * (levels - 1.0)) * texelFetch(tSkyOcclusion, px, 0).a;
    vec3 diffuse, f0;
    gbufferAlbedo(tAlbedo, px, diffuse, f0);
    vec3 f = fresnelSchlick(f0, abs(dot(nr.xyz, v)));
    // Rough surfaces reflect less sharply and less strongly (a cheap split-sum stand-in).
    f *= (1.0 - nr.w) * (1.0 - nr.w);
    return vec4(scrub(env * f), 1.0);
}
BODHI_PASS_MAIN(shade)
