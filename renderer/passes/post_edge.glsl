// Post 2 of 2, final. Reads: the graded frame (tInput; its alpha the edge weight post_grade.glsl
// computed from depth). Writes: sRGB RGBA8, rows top-down, at the asked size: with
// quality.supersample = k, each pixel is the mean of the k x k rendered pixels under it, each
// through the edge blur and clamp below (a box filter of the display-linear colour, before the
// sRGB curve).
// A Sobel operator on linear depth finds silhouettes (post_grade writes it as the graded frame's
// alpha); there the colour is blended with its 3x3 neighbourhood (the original demo's cheap
// anti-aliasing). Most pixels have no edge weight anywhere in their 3x3: they read only those 9.
//
// Isolated pixels (quality.edge_blur too): a pixel outside the luminance range of its 8
// neighbours is replaced by the nearest of them (the darkest or the brightest; by luminance, not
// per channel, which would build a colour darker than every neighbour). One sample a pixel cannot
// resolve a sub-pixel feature (a sliver of the scanned mesh with an outlying normal, a normal-map
// texel at a grazing angle); it shows as one isolated dark or bright pixel, which a supersampled
// frame averages to almost nothing. A pixel with any neighbour like it (edges, gradients, 1-pixel
// lines) is kept. Near silhouettes the blur's strength changes from pixel to pixel and can make
// new isolated pixels (a thin dark brick gap left unblurred beside brightened neighbours), so
// there the 3x3 is clamped first, blurred, and the blurred pixel clamped again into the range of
// its neighbours' blurred values (a 5x5 read).

// The 5x5 window around the pixel, private to the invocation: module scope, so that the helpers
// index it instead of receiving a copy of an array per call.
vec3 gCol[25];   // graded colour as read (the inner 3x3 always; the ring only near an edge)
float gLum[25];  // its luminance
vec3 gWork[25];  // the inner 3x3 clamped, then blurred
float gWorkLum[25];  // the blurred inner 3x3's luminance

// The colour of cell k of gCol (or gWork) kept inside the luminance range of the 8 cells around
// it (k not on the window's border).
vec3 clampToNeighbours(int k, bool work) {
    vec3 c = work ? gWork[k] : gCol[k];
    vec3 cLo = c, cHi = c;
    float lLo = 1e30, lHi = -1e30;
    for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) {
            if (i == 0 && j == 0) continue;
            vec3 n = work ? gWork[k + j * 5 + i] : gCol[k + j * 5 + i];
            float l = work ? gWorkLum[k + j * 5 + i] : gLum[k + j * 5 + i];
            if (l < lLo) { lLo = l; cLo = n; }
            if (l > lHi) { lHi = l; cHi = n; }
        }
    float l = work ? gWorkLum[k] : gLum[k];
    return l < lLo ? cLo : (l > lHi ? cHi : c);
}

// The resolved frame of temporal accumulation sharpened by u.post.x: the resolve resamples
// jittered samples onto the output pixels, which softens a moving view. An unsharp mask over the
// 4 neighbours, kept per channel within the range of the pixel and those neighbours, so an edge
// gets steeper but never overshoots (no halo, no ringing) and flat regions are untouched.
vec3 sharpened(ivec2 px, vec3 c, ivec2 size) {
    vec3 e = texelFetch(tInput, min(px + ivec2(1, 0), size - 1), 0).rgb;
    vec3 w = texelFetch(tInput, max(px - ivec2(1, 0), ivec2(0)), 0).rgb;
    vec3 n = texelFetch(tInput, min(px + ivec2(0, 1), size - 1), 0).rgb;
    vec3 s = texelFetch(tInput, max(px - ivec2(0, 1), ivec2(0)), 0).rgb;
    vec3 lo = min(c, min(min(e, w), min(n, s)));
    vec3 hi = max(c, max(max(e, w), max(n, s)));
    return clamp(c + u.post.x * (c - 0.25 * (e + w + n + s)), lo, hi);
}

vec3 edgeShade(ivec2 px) {
    ivec2 size = ivec2(u.viewport.xy);
    vec3 c = texelFetch(tInput, px, 0).rgb;
    if (u.edgeBlur > 0.5) {
        const int inner[9] = int[9](6, 7, 8, 11, 12, 13, 16, 17, 18);
        float e[9];
        float eMax = 0.0;
        for (int k = 0; k < 9; ++k) {
            int i = inner[k];
            vec4 g = texelFetch(tInput, clamp(px + ivec2(i % 5 - 2, i / 5 - 2), ivec2(0), size - 1), 0);
            gCol[i] = g.rgb;
            gLum[i] = luminance(g.rgb);
            e[k] = g.a;
            eMax = max(eMax, e[k]);
        }
        if (eMax == 0.0) {
            c = clampToNeighbours(12, false);  // no blur nearby: the clamp alone
        } else {
            for (int i = 0; i < 25; ++i)
                if (i % 5 == 0 || i % 5 == 4 || i < 5 || i >= 20) {
                    gCol[i] = texelFetch(tInput, clamp(px + ivec2(i % 5 - 2, i / 5 - 2), ivec2(0), size - 1), 0).rgb;
                    gLum[i] = luminance(gCol[i]);
                }
            // The inner 3x3 clamped, each of them blurred over its 3x3 (border cells as read),
            // then the centre clamped into its neighbours' blurred range.
            for (int i = 0; i < 25; ++i) gWork[i] = gCol[i];
            for (int k = 0; k < 9; ++k) gWork[inner[k]] = clampToNeighbours(inner[k], false);
            vec3 blurred[9];
            for (int k = 0; k < 9; ++k) {
                int n = inner[k];
                vec3 sum = vec3(0.0);
                for (int j = -1; j <= 1; ++j)
                    for (int i = -1; i <= 1; ++i) sum += gWork[n + j * 5 + i];
                blurred[k] = mix(gWork[n], sum / 9.0, e[k] * 0.8);
            }
            for (int k = 0; k < 9; ++k) {
                gWork[inner[k]] = blurred[k];
                gWorkLum[inner[k]] = luminance(blurred[k]);
            }
            c = clampToNeighbours(12, true);
        }
    }
    if (u.post.x > 0.0) c = sharpened(px, c, size);
    return c;
}

vec4 shade(ivec2 px) {
    vec3 c;
    BODHI_SUPERSAMPLE_MEAN(edgeShade, px, c)
    return srgbPixel(c);
}
BODHI_PASS_MAIN(shade)
