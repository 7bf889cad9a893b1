// Stage 6, specular. Reads: depth, normals (w = roughness), albedo (F0 from decodeSpecular), shadow. Writes: the
// sun's Cook-Torrance specular radiance (glTF's GGX, separable Smith, Schlick), shadowed.
vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(0.0, 0.0, 0.0, 1.0);
    vec4 nr = texelFetch(tNormals, px, 0);
    vec3 world = worldFromDepth(px, depth);
    vec3 v = normalize(u.eyePos.xyz - world);
    vec3 diffuse, f0;
    gbufferAlbedo(tAlbedo, px, diffuse, f0);
    float vis = texelFetch(tShadow, px, 0).r;
    vec3 s = cookTorrance(nr.xyz, v, u.sunDir.xyz, nr.w, f0) * u.sunRadiance.rgb * vis;
    return vec4(scrub(s), 1.0);
}
BODHI_PASS_MAIN(shade)
