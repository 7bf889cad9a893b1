// Stage 4, shadow. Reads: depth, normals, shadow moments. Writes: the sun's visibility (r)
// by VSM or EVSM (u.shadowFilter, quality.shadow_filter).
// Moments are averaged over a rotated Poisson disk first (filtering moments is what makes VSM
// filterable), then Chebyshev's bound is taken once.
float interleavedGradientNoise(vec2 p) { return fract(52.9829189 * fract(dot(p, vec2(0.06711056, 0.00583715)))); }

vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(1.0);
    vec3 world = worldFromDepth(px, depth);
    vec3 n = texelFetch(tNormals, px, 0).xyz;
    // A small normal offset (in shadow texels) keeps grazing surfaces off their own moments.
    world += n * (u.shadowTexel * 1.5);
    vec4 lc = u.lightViewProj * vec4(world, 1.0);
    vec2 uv = lc.xy / lc.w * 0.5 + 0.5;
    float t = (-(u.lightView * vec4(world, 1.0)).z - u.lightNear) * u.lightInvRange;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return vec4(1.0);
    float angle = 6.2831853 * interleavedGradientNoise(vec2(px));
    mat2 rot = mat2(cos(angle), sin(angle), -sin(angle), cos(angle));
    int taps = int(u.poissonTaps);
    vec4 m = vec4(0.0);
    for (int i = 0; i < taps; ++i)
        m += textureLod(tMoments, uv + rot * u.poisson[i].xy * u.poissonRadiusUv, 0.0);
    m /= float(max(taps, 1));
    float vis = shadowVisibility(m, t, u.minVariance, u.bleedReduction, u.shadowFilter,
                                 u.evsmExponent);
    return vec4(vis, vis, vis, 1.0);
}
BODHI_PASS_MAIN(shade)
