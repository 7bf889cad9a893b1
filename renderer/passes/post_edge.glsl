// Post 2 of 2, final. Reads: the graded frame (tInput), depth. Writes: sRGB RGBA8, rows top-down.
// A Sobel operator on linear depth finds silhouettes; there the colour is blended with its 3x3
// neighbourhood (the original demo's cheap anti-aliasing).
vec4 shade(ivec2 px) {
    ivec2 size = ivec2(u.viewport.xy);
    vec3 c = texelFetch(tInput, px, 0).rgb;
    if (u.edgeBlur > 0.5) {
        float z[9];
        vec3 sum = vec3(0.0);
        for (int i = 0; i < 9; ++i) {
            ivec2 q = clamp(px + ivec2(i % 3 - 1, i / 3 - 1), ivec2(0), size - 1);
            z[i] = linearViewDepth(texelFetch(tDepth, q, 0).r);
            sum += texelFetch(tInput, q, 0).rgb;
        }
        float gx = (z[2] + 2.0 * z[5] + z[8]) - (z[0] + 2.0 * z[3] + z[6]);
        float gy = (z[6] + 2.0 * z[7] + z[8]) - (z[0] + 2.0 * z[1] + z[2]);
        float edge = clamp(sqrt(gx * gx + gy * gy) / max(z[4], 1e-3) * 4.0, 0.0, 1.0);
        c = mix(c, sum / 9.0, edge * 0.8);
    }
    return vec4(linearToSrgb(c.r), linearToSrgb(c.g), linearToSrgb(c.b), 1.0);
}
BODHI_PASS_MAIN(shade)
