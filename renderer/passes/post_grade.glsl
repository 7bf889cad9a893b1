// Post 1 of 2. Reads: composite, diffuse, reflection, SSAO, the material occlusion (emissive
// target's alpha). Writes: the graded LDR frame (linear 0..1). SSAO times the material's
// occlusion darkens only the ambient terms (sky diffuse and reflections): direct light already
// has its shadow. Then exposure, ACES tone map and a mild grade (contrast, saturation).
vec4 shade(ivec2 px) {
    vec3 c = texelFetch(tComposite, px, 0).rgb;
    float depth = texelFetch(tDepth, px, 0).r;
    if (!isSky(depth)) {
        float ao = mix(1.0, texelFetch(tSsao, px, 0).r, u.ssaoStrength) * gbufferEmissive(tEmissive, px).a;
        vec3 ambient = texelFetch(tDiffuse, px, 0).rgb + texelFetch(tReflection, px, 0).rgb;
        c -= ambient * (1.0 - ao);
    }
    return vec4(toneMapGrade(c, u.exposure), 1.0);
}
BODHI_PASS_MAIN(shade)
