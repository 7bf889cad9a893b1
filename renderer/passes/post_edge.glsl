// Post 2 of 2, final. Reads: the graded frame (tInput), depth. Writes: sRGB RGBA8, rows top-down,
// at the asked size: with quality.supersample = k, each pixel is the mean of the k x k rendered
// pixels under it, each through the edge filter below (a box filter of the display-linear
// colour, before the sRGB curve).
//
// The edge filter (quality.edge_blur), in three steps over the rendered pixels:
//   1. Clamp: a pixel outside the luminance range of its 8 neighbours is replaced by the nearest
//      of them (the darkest or the brightest; by luminance, not per channel, which would build a
//      colour darker than every neighbour). One sample a pixel cannot resolve a sub-pixel
//      feature (a sliver of the scanned mesh with an outlying normal, a normal-map texel at a
//      grazing angle); it shows as one isolated dark or bright pixel, which a supersampled frame
//      averages to almost nothing. A pixel with any neighbour like it (edges, gradients, 1-pixel
//      lines) is kept.
//   2. Blur: a Sobel operator on linear depth finds silhouettes; there the clamped colour is
//      blended with its clamped 3x3 neighbourhood (the original demo's cheap anti-aliasing).
//   3. Near silhouettes the blur's strength changes from pixel to pixel and can make new
//      isolated pixels (a thin dark brick gap left unblurred beside brightened neighbours), so
//      where any of the 3x3 is blurred the blurred pixel is clamped again into the range of its
//      neighbours' blurred values; elsewhere the clamped pixel is the result.
// A pixel's result depends on the graded colour within 3 pixels and depth within 2. The compute
// variant shares those windows across a workgroup through shared memory; the fragment variant
// gathers them per pixel. Both run the same functions on the same values in the same order.

// `c` kept inside the luminance range of its 8 neighbours n (rows top to bottom, the centre
// left out).
vec3 clampToRange(vec3 c, vec3 n[8]) {
    vec3 cLo = c, cHi = c;
    float lLo = 1e30, lHi = -1e30;
    for (int m = 0; m < 8; ++m) {
        float l = luminance(n[m]);
        if (l < lLo) { lLo = l; cLo = n[m]; }
        if (l > lHi) { lHi = l; cHi = n[m]; }
    }
    float l = luminance(c);
    return l < lLo ? cLo : (l > lHi ? cHi : c);
}

// Sobel on the linear depths of a 3x3 (row by row, z[4] the centre): 0 flat, 1 a silhouette.
float sobelEdge(float z[9]) {
    float gx = (z[2] + 2.0 * z[5] + z[8]) - (z[0] + 2.0 * z[3] + z[6]);
    float gy = (z[6] + 2.0 * z[7] + z[8]) - (z[0] + 2.0 * z[1] + z[2]);
    return clamp(sqrt(gx * gx + gy * gy) / max(z[4], 1e-3) * 4.0, 0.0, 1.0);
}

// A clamped pixel blended towards the mean of its clamped 3x3 (sum9) by its edge weight.
vec3 blurAtEdge(vec3 clamped, vec3 sum9, float edge) { return mix(clamped, sum9 / 9.0, edge * 0.8); }

#ifdef BODHI_COMPUTE
// One invocation per rendered pixel of a T x T tile (T = (kFinalGroup / k) k: whole output
// pixels), windows in shared memory over the tile and 3 pixels around it, every array indexed
// by the same tile cell (row by row, side S = T + 6).
const int kTileSide = kFinalGroup + 6;
shared vec3 sCol[kTileSide * kTileSide];  // graded colour as read; then each pixel's result
shared float sZ[kTileSide * kTileSide];   // linear depth
shared vec3 sCl[kTileSide * kTileSide];   // step 1, within 2 of the tile
shared float sE[kTileSide * kTileSide];   // edge weight, within 2 of the tile
shared vec3 sB[kTileSide * kTileSide];    // step 2, within 1 of the tile

void main() {
    const int threads = kFinalGroup * kFinalGroup;
    const int k = max(int(u.supersample + 0.5), 1);
    const int per = kFinalGroup / k, T = per * k, S = T + 6;
    const ivec2 size = ivec2(u.viewport.xy);  // rendered pixels
    const ivec2 base = ivec2(gl_WorkGroupID.xy) * T - 3;
    const int lid = int(gl_LocalInvocationIndex);
    const bool filtered = u.edgeBlur > 0.5;
    for (int i = lid; i < S * S; i += threads) {
        ivec2 q = clamp(base + ivec2(i % S, i / S), ivec2(0), size - 1);
        sCol[i] = texelFetch(tInput, q, 0).rgb;
        if (filtered) sZ[i] = linearViewDepth(texelFetch(tDepth, q, 0).r);
    }
    barrier();
    if (filtered) {
        for (int i = lid; i < (S - 2) * (S - 2); i += threads) {
            int c = (1 + i / (S - 2)) * S + 1 + i % (S - 2);
            vec3 n[8];
            float z[9];
            int m = 0;
            for (int j = -1; j <= 1; ++j)
                for (int x = -1; x <= 1; ++x) {
                    int o = c + j * S + x;
                    z[(j + 1) * 3 + x + 1] = sZ[o];
                    if (j != 0 || x != 0) n[m++] = sCol[o];
                }
            sCl[c] = clampToRange(sCol[c], n);
            sE[c] = sobelEdge(z);
        }
    }
    barrier();
    if (filtered) {
        for (int i = lid; i < (S - 4) * (S - 4); i += threads) {
            int c = (2 + i / (S - 4)) * S + 2 + i % (S - 4);
            vec3 sum = vec3(0.0);
            for (int j = -1; j <= 1; ++j)
                for (int x = -1; x <= 1; ++x) sum += sCl[c + j * S + x];
            sB[c] = blurAtEdge(sCl[c], sum, sE[c]);
        }
    }
    barrier();
    const ivec2 l = ivec2(gl_LocalInvocationID.xy);
    vec3 result = vec3(0.0);
    if (l.x < T && l.y < T) {
        int c = (l.y + 3) * S + l.x + 3;
        result = sCol[c];
        if (filtered) {
            float eMax = 0.0;
            for (int j = -1; j <= 1; ++j)
                for (int x = -1; x <= 1; ++x) eMax = max(eMax, sE[c + j * S + x]);
            if (eMax == 0.0) {
                result = sCl[c];
            } else {
                vec3 n[8];
                int m = 0;
                for (int j = -1; j <= 1; ++j)
                    for (int x = -1; x <= 1; ++x)
                        if (j != 0 || x != 0) n[m++] = sB[c + j * S + x];
                result = clampToRange(sB[c], n);
            }
        }
    }
    barrier();
    if (l.x < T && l.y < T) sCol[l.y * T + l.x] = result;
    barrier();
    // The output pixels: the mean of their k x k (BODHI_SUPERSAMPLE_MEAN's order).
    const ivec2 px = ivec2(gl_WorkGroupID.xy) * per + l;
    const ivec2 outSize = imageSize(uOut);
    if (l.x < per && l.y < per && px.x < outSize.x && px.y < outSize.y) {
        vec3 c = vec3(0.0);
        for (int j = 0; j < k; ++j)
            for (int x = 0; x < k; ++x) c += sCol[(l.y * k + j) * T + l.x * k + x];
        c /= float(k * k);
        ivec2 dst = px;
        ivec2 size = outSize;
        BODHI_FLIP_DST
        imageStore(uOut, dst, srgbPixel(c));
    }
}
#else
// Per pixel: the 7x7 colour and 5x5 depth windows around it, private to the invocation (module
// scope, so that the helpers index them instead of receiving copies).
vec3 gCol[49];  // colour, 7x7 around the pixel
float gZ[25];   // linear depth, 5x5
vec3 gCl[25];   // step 1, 5x5
float gE[9];    // edge weight, 3x3
vec3 gB[9];     // step 2, 3x3

vec3 edgeShade(ivec2 px) {
    const ivec2 size = ivec2(u.viewport.xy);
    if (u.edgeBlur <= 0.5) return texelFetch(tInput, px, 0).rgb;
    for (int i = 0; i < 49; ++i)
        gCol[i] = texelFetch(tInput, clamp(px + ivec2(i % 7 - 3, i / 7 - 3), ivec2(0), size - 1), 0).rgb;
    for (int i = 0; i < 25; ++i)
        gZ[i] = linearViewDepth(
            texelFetch(tDepth, clamp(px + ivec2(i % 5 - 2, i / 5 - 2), ivec2(0), size - 1), 0).r);
    for (int i = 0; i < 25; ++i) {
        int c = (i / 5 + 1) * 7 + i % 5 + 1;  // the same cell in the 7x7
        vec3 n[8];
        int m = 0;
        for (int j = -1; j <= 1; ++j)
            for (int x = -1; x <= 1; ++x)
                if (j != 0 || x != 0) n[m++] = gCol[c + j * 7 + x];
        gCl[i] = clampToRange(gCol[c], n);
    }
    float eMax = 0.0;
    for (int i = 0; i < 9; ++i) {
        int c = (i / 3 + 1) * 5 + i % 3 + 1;  // the same cell in the 5x5
        float z[9];
        for (int j = -1; j <= 1; ++j)
            for (int x = -1; x <= 1; ++x) z[(j + 1) * 3 + x + 1] = gZ[c + j * 5 + x];
        gE[i] = sobelEdge(z);
        eMax = max(eMax, gE[i]);
    }
    if (eMax == 0.0) return gCl[12];
    for (int i = 0; i < 9; ++i) {
        int c = (i / 3 + 1) * 5 + i % 3 + 1;
        vec3 sum = vec3(0.0);
        for (int j = -1; j <= 1; ++j)
            for (int x = -1; x <= 1; ++x) sum += gCl[c + j * 5 + x];
        gB[i] = blurAtEdge(gCl[c], sum, gE[i]);
    }
    vec3 n[8];
    int m = 0;
    for (int i = 0; i < 9; ++i)
        if (i != 4) n[m++] = gB[i];
    return clampToRange(gB[4], n);
}

vec4 shade(ivec2 px) {
    vec3 c;
    BODHI_SUPERSAMPLE_MEAN(edgeShade, px, c)
    return srgbPixel(c);
}
BODHI_PASS_MAIN(shade)
#endif
