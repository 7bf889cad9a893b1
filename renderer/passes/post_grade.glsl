// Post 1 of 2. Reads: composite, diffuse, reflection, SSAO. Writes: the graded LDR frame (linear
// 0..1). SSAO darkens only the ambient terms (sky diffuse and reflections): direct light already
// has its shadow. Then exposure, ACES tone map and a mild grade (contrast, saturation).
vec4 shade(ivec2 px) {
    vec3 c = texelFetch(tComposite, px, 0).rgb;
    float depth = texelFetch(tDepth, px, 0).r;
    if (!isSky(depth)) {
        float ao = mix(1.0, texelFetch(tSsao, px, 0).r, u.ssaoParams.w);
        vec3 ambient = texelFetch(tDiffuse, px, 0).rgb + texelFetch(tReflection, px, 0).rgb;
        c -= ambient * (1.0 - ao);
    }
    c = acesFilm(max(c, vec3(0.0)) * u.clip.z);
    float l = dot(c, vec3(0.2126, 0.7152, 0.0722));
    c = mix(vec3(l), c, 1.08);                          // saturation
    c = clamp((c - 0.5) * 1.05 + 0.5, 0.0, 1.0);        // contrast
    return vec4(c, 1.0);
}
BODHI_PASS_MAIN(shade)
