// Stage 8, composite. Reads: depth, normals, albedo, emissive (when the scene has it), shadow,
// diffuse, specular, reflection, the culled point lights, the lat-long sky (the background).
// Writes: the lit HDR frame (linear, before exposure), sky where no geometry. Emitted radiance is added here, lit by nothing.
layout(std430, binding = kSsboLights) readonly buffer Lights { PointLight lights[]; };
layout(std430, binding = kSsboTiles) readonly buffer Tiles { uint tiles[]; };

vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    vec3 world = worldFromDepth(px, depth);
    if (isSky(depth)) {
        vec3 dir = normalize(world - u.eyePos.xyz);
        return vec4(scrub(skyBackground(tSkyBackground, dir)), 1.0);
    }
    vec4 nr = texelFetch(tNormals, px, 0);
    vec3 albedo, f0;
    gbufferAlbedo(tAlbedo, px, albedo, f0);
    vec3 n = nr.xyz, v = normalize(u.eyePos.xyz - world);
    float vis = texelFetch(tShadow, px, 0).r;
    vec3 c = texelFetch(tDiffuse, px, 0).rgb + texelFetch(tReflection, px, 0).rgb +
             texelFetch(tSpecular, px, 0).rgb + gbufferEmissive(tEmissive, px).rgb;
    // Sun, Lambert diffuse (the specular term is its own stage).
    c += albedo / kPi * clamp(dot(n, u.sunDir.xyz), 0.0, 1.0) * u.sunRadiance.rgb * vis;
    // Point lights of this pixel's tile. As in the original demo, each is shadowed through the
    // sun's VSM visibility (a stylised approximation, measured in docs/accuracy.md).
    ivec2 tile = px / kTileSize;
    uint base = uint(tile.y * u.tilesX + tile.x) * uint(kMaxLightsPerTile + 1);
    uint count = tiles[base];
    float lightVis = mix(1.0, vis, 0.75);
    for (uint i = 0u; i < count; ++i) {
        PointLight L = lights[tiles[base + 1u + i]];
        vec3 d = L.positionRadius.xyz - world;
        float dist = length(d);
        if (dist >= L.positionRadius.w) continue;
        vec3 l = d / max(dist, 1e-4);
        vec3 radiance = L.color.rgb *
                        pointLightFalloff(dist / L.color.w, L.positionRadius.w / L.color.w) *
                        lightVis;
        float ndl = clamp(dot(n, l), 0.0, 1.0);
        c += (albedo / kPi * ndl + cookTorrance(n, v, l, nr.w, f0)) * radiance;
    }
    return vec4(scrub(c), 1.0);
}
BODHI_PASS_MAIN(shade)
