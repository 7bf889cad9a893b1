// Post 2 of 2, final. Reads: the graded frame (tInput), depth. Writes: sRGB RGBA8, rows top-down.
// A Sobel operator on linear depth finds silhouettes; there the colour is blended with its 3x3
// neighbourhood (the original demo's cheap anti-aliasing). The grade pass already replaced
// isolated outliers of its own output; a blur whose strength changes from pixel to pixel can make
// new ones (a thin dark brick gap left unblurred beside neighbours brightened by the silhouette),
// so the blurred pixel is clamped again into the luminance range of its 8 neighbours' blurred
// values (a 5x5 read).
float edgeWeight(float z[25], int c) {
    // Sobel on the 3x3 around cell c of the 5x5 window (c not on its border).
    float gx = (z[c - 4] + 2.0 * z[c + 1] + z[c + 6]) - (z[c - 6] + 2.0 * z[c - 1] + z[c + 4]);
    float gy = (z[c + 4] + 2.0 * z[c + 5] + z[c + 6]) - (z[c - 6] + 2.0 * z[c - 5] + z[c - 4]);
    return clamp(sqrt(gx * gx + gy * gy) / max(z[c], 1e-3) * 4.0, 0.0, 1.0);
}

vec3 blurredAt(vec3 col[25], float z[25], int c) {
    vec3 sum = vec3(0.0);
    for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) sum += col[c + j * 5 + i];
    return mix(col[c], sum / 9.0, edgeWeight(z, c) * 0.8);
}

vec4 shade(ivec2 px) {
    ivec2 size = ivec2(u.viewport.xy);
    vec3 c = texelFetch(tInput, px, 0).rgb;
    if (u.edgeBlur > 0.5) {
        float z[25];
        vec3 col[25];
        for (int i = 0; i < 25; ++i) {
            ivec2 q = clamp(px + ivec2(i % 5 - 2, i / 5 - 2), ivec2(0), size - 1);
            z[i] = linearViewDepth(texelFetch(tDepth, q, 0).r);
            col[i] = texelFetch(tInput, q, 0).rgb;
        }
        c = blurredAt(col, z, 12);
        vec3 cLo = c, cHi = c;
        float lLo = 1e30, lHi = -1e30;
        for (int j = -1; j <= 1; ++j)
            for (int i = -1; i <= 1; ++i) {
                if (i == 0 && j == 0) continue;
                vec3 n = blurredAt(col, z, 12 + j * 5 + i);
                float l = luminance(n);
                if (l < lLo) { lLo = l; cLo = n; }
                if (l > lHi) { lHi = l; cHi = n; }
            }
        float l = luminance(c);
        c = l < lLo ? cLo : (l > lHi ? cHi : c);
    }
    return vec4(linearToSrgb(c.r), linearToSrgb(c.g), linearToSrgb(c.b), 1.0);
}
BODHI_PASS_MAIN(shade)
