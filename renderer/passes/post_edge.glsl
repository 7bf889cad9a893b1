// Post 2 of 2, final. Reads: the graded frame (tInput), depth. Writes: sRGB RGBA8, rows top-down.
// A Sobel operator on linear depth finds silhouettes; there the colour is blended with its 3x3
// neighbourhood (the original demo's cheap anti-aliasing). Before that, the pixel is clamped to
// the range of its 8 neighbours: one sample per pixel cannot resolve a sub-pixel feature (a sliver
// of the scanned mesh with an outlying normal, a normal-map texel at grazing angles), which then
// shows as one isolated dark or bright pixel; a supersampled frame averages it to almost nothing,
// and the clamp leaves every pixel that has a neighbour like it (edges, 1-pixel lines) untouched.
vec4 shade(ivec2 px) {
    ivec2 size = ivec2(u.viewport.xy);
    vec3 c = texelFetch(tInput, px, 0).rgb;
    if (u.edgeBlur > 0.5) {
        float z[9];
        // The darkest and brightest neighbour by luminance (not per channel, which would build
        // a colour darker than every neighbour).
        vec3 sum = vec3(0.0), cLo = c, cHi = c;
        float lLo = 1e30, lHi = -1e30;
        for (int i = 0; i < 9; ++i) {
            ivec2 q = clamp(px + ivec2(i % 3 - 1, i / 3 - 1), ivec2(0), size - 1);
            z[i] = linearViewDepth(texelFetch(tDepth, q, 0).r);
            vec3 ci = texelFetch(tInput, q, 0).rgb;
            sum += ci;
            if (i == 4) continue;
            float l = luminance(ci);
            if (l < lLo) { lLo = l; cLo = ci; }
            if (l > lHi) { lHi = l; cHi = ci; }
        }
        float l = luminance(c);
        vec3 kept = l < lLo ? cLo : (l > lHi ? cHi : c);
        sum += kept - c;
        c = kept;
        float gx = (z[2] + 2.0 * z[5] + z[8]) - (z[0] + 2.0 * z[3] + z[6]);
        float gy = (z[6] + 2.0 * z[7] + z[8]) - (z[0] + 2.0 * z[1] + z[2]);
        float edge = clamp(sqrt(gx * gx + gy * gy) / max(z[4], 1e-3) * 4.0, 0.0, 1.0);
        c = mix(c, sum / 9.0, edge * 0.8);
    }
    return vec4(linearToSrgb(c.r), linearToSrgb(c.g), linearToSrgb(c.b), 1.0);
}
BODHI_PASS_MAIN(shade)
