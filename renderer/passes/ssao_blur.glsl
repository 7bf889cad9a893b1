// Stage 9 (blurred), the SSAO blur: an n x n box (16 taps = 4x4 covering the noise tile) that
// skips taps across depth discontinuities. Reads: raw SSAO (tInput: r is averaged, g is this
// pixel's own, noise-free part; see ssao.glsl), depth. Writes: SSAO = clamp(mean r + g, 0, 1).
vec4 shade(ivec2 px) {
    int taps = int(u.ssaoBlurTaps);
    vec2 c = texelFetch(tInput, px, 0).rg;
    float centre = c.x;
    if (taps <= 1) return vec4(vec3(clamp(c.x + c.y, 0.0, 1.0)), 1.0);
    int side = int(floor(sqrt(float(taps)) + 0.5));
    float z0 = linearViewDepth(texelFetch(tDepth, px, 0).r);
    ivec2 size = ivec2(u.viewport.xy);
    float sum = 0.0, wsum = 0.0;
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x) {
            ivec2 q = clamp(px + ivec2(x, y) - ivec2(side / 2), ivec2(0), size - 1);
            float z = linearViewDepth(texelFetch(tDepth, q, 0).r);
            float w = abs(z - z0) < 0.05 * z0 ? 1.0 : 0.0;
            sum += texelFetch(tInput, q, 0).r * w;
            wsum += w;
        }
    // Clamped after averaging: a GTAO slice alone may exceed 1 (see ssao.glsl). g is not
    // averaged: it is exact per pixel, and blurring it smeared the normal map's detail.
    float ao = clamp((wsum > 0.0 ? sum / wsum : centre) + c.y, 0.0, 1.0);
    return vec4(ao, ao, ao, 1.0);
}
BODHI_PASS_MAIN(shade)
