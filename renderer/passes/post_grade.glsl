// Post 1 of 2. Reads: composite, diffuse, reflection, SSAO (without sky occlusion), the material
// occlusion (emissive target's alpha). Writes: the graded LDR frame (linear 0..1). The material's
// occlusion, and SSAO where sky occlusion is off, darken only the ambient terms (sky diffuse and
// reflections): direct light already has its shadow. With sky occlusion on, those terms are
// already occluded by the scene and SSAO is not applied (u.ssaoStrength 0; FrameGraph.h,
// unreadWith). Then exposure, ACES tone map and a mild grade (contrast, saturation).
// Alpha: the final pass's edge weight (post_edge.glsl), a Sobel operator on linear depth over
// the pixel's 3x3, 0 flat and 1 a silhouette; computed here, where depth is read anyway, so
// that the final pass reads one texture and can tell from its 3x3 alone whether to blur.
// Sobel on linear depth around px (neighbours clamped to the frame), scaled by its own depth.
float edgeWeight(ivec2 px) {
    ivec2 hi = ivec2(u.viewport.xy) - 1;
    float z[9];
    for (int i = 0; i < 9; ++i)
        z[i] = linearViewDepth(texelFetch(tDepth, clamp(px + ivec2(i % 3 - 1, i / 3 - 1), ivec2(0), hi), 0).r);
    float gx = (z[2] + 2.0 * z[5] + z[8]) - (z[0] + 2.0 * z[3] + z[6]);
    float gy = (z[6] + 2.0 * z[7] + z[8]) - (z[0] + 2.0 * z[1] + z[2]);
    return clamp(sqrt(gx * gx + gy * gy) / max(z[4], 1e-3) * 4.0, 0.0, 1.0);
}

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
    return vec4(toneMapGrade(c, u.exposure), u.edgeBlur > 0.5 ? edgeWeight(px) : 0.0);
}
BODHI_PASS_MAIN(shade)
