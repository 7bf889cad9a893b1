// Post 1 of 2. Reads: composite, diffuse, reflection, SSAO (without sky occlusion), the material
// occlusion (emissive target's alpha). Writes: the graded LDR frame (linear 0..1). The material's
// occlusion, and SSAO where sky occlusion is off, darken only the ambient terms (sky diffuse and
// reflections): direct light already has its shadow. With sky occlusion on, those terms are
// already occluded by the scene and SSAO is not applied (u.ssaoStrength 0; FrameGraph.h,
// unreadWith). Then exposure, ACES tone map and a mild grade (contrast, saturation).
vec4 shade(ivec2 px) {
    vec3 c = texelFetch(tComposite, px, 0).rgb;
    float depth = texelFetch(tDepth, px, 0).r;
    if (!isSky(depth)) {
        float ao = gbufferEmissive(tEmissive, px).a;
        // Not read at all when off: the SSAO target then holds whatever an earlier frame left.
        if (u.ssaoStrength > 0.0) ao *= mix(1.0, texelFetch(tSsao, px, 0).r, u.ssaoStrength);
        vec3 ambient = texelFetch(tDiffuse, px, 0).rgb + texelFetch(tReflection, px, 0).rgb;
        c -= ambient * (1.0 - ao);
    }
    return vec4(toneMapGrade(c, u.exposure), 1.0);
}
BODHI_PASS_MAIN(shade)
