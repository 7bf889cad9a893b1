// Post 1 of 2. Reads: composite, diffuse, reflection, SSAO, the material occlusion (emissive
// target's alpha). Writes: the graded LDR frame (linear 0..1). SSAO times the material's
// occlusion darkens only the ambient terms (sky diffuse and reflections): direct light already
// has its shadow. Then exposure, ACES tone map and a mild grade (contrast, saturation); then the
// isolated-outlier clamp below.
vec3 graded(ivec2 px) {
    vec3 c = texelFetch(tComposite, px, 0).rgb;
    float depth = texelFetch(tDepth, px, 0).r;
    if (!isSky(depth)) {
        float ao = mix(1.0, texelFetch(tSsao, px, 0).r, u.ssaoStrength) * gbufferEmissive(tEmissive, px).a;
        vec3 ambient = texelFetch(tDiffuse, px, 0).rgb + texelFetch(tReflection, px, 0).rgb;
        c -= ambient * (1.0 - ao);
    }
    return toneMapGrade(c, u.exposure);
}

// With the edge blur on (quality.edge_blur, the post anti-aliasing), a pixel outside the luminance
// range of its 8 neighbours is replaced by the nearest of them (darkest or brightest; by
// luminance, not per channel, which would build a colour darker than every neighbour). One sample
// a pixel cannot resolve a sub-pixel feature (a sliver of the scanned mesh with an outlying
// normal, a normal-map texel at a grazing angle); it shows as one isolated dark or bright pixel,
// which a supersampled frame averages to almost nothing. A pixel with any neighbour like it
// (edges, gradients, 1-pixel lines) is kept. Here, before the edge blur, so that the blur averages
// clean neighbours.
vec4 shade(ivec2 px) {
    vec3 c = graded(px);
    if (u.edgeBlur > 0.5) {
        ivec2 size = ivec2(u.viewport.xy);
        vec3 cLo = c, cHi = c;
        float lLo = 1e30, lHi = -1e30;
        for (int i = 0; i < 9; ++i) {
            if (i == 4) continue;
            vec3 ci = graded(clamp(px + ivec2(i % 3 - 1, i / 3 - 1), ivec2(0), size - 1));
            float l = luminance(ci);
            if (l < lLo) { lLo = l; cLo = ci; }
            if (l > lHi) { lHi = l; cHi = ci; }
        }
        float l = luminance(c);
        c = l < lLo ? cLo : (l > lHi ? cHi : c);
    }
    return vec4(c, 1.0);
}
BODHI_PASS_MAIN(shade)
