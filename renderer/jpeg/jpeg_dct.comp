// JPEG pass 1 of 6. Reads: the RGBA8 image at kTexInput (rows top-down), the zig-zag table of
// kSsboJpegTables. Writes: kSsboJpegCoef, the quantised coefficients of each MCU, each block in
// zig-zag order (the order pass 2 codes them in): 4:2:0, 384 per 16x16 MCU (Y00 Y01
// Y10 Y11 Cb Cr); 4:4:4 (j.chroma.x), 192 per 8x8 MCU (Y Cb Cr). One workgroup per 16x16
// pixels (one 4:2:0 MCU, or 2x2 of 4:4:4's): JFIF colour conversion, the 2x2 chroma average
// (4:2:0 only), separable float DCT, quantisation.
layout(local_size_x = 16, local_size_y = 16) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegCoef) writeonly buffer Coef { int coef[]; };
// Huffman codes (pass 2's), then the zig-zag position of each natural-order coefficient.
layout(std430, binding = kSsboJpegTables) readonly buffer Tables {
    uint huff[1024];
    uint zigzagOf[64];
};

shared float sY[256];
shared float sCb[256];
shared float sCr[256];
shared float sC[128];  // 4:2:0: downsampled Cb then Cr, 8x8 each
shared float sT[768];  // after the row transform: 6 blocks (4:2:0) or 12 (4:4:4)
shared float sM[64];   // DCT basis: sM[u * 8 + x] = C(u) / 2 * cos((2x + 1) u pi / 16)

bool full444() { return j.chroma.x != 0; }
int blockCount() { return full444() ? 12 : 6; }

// 4:4:4: block b is component b % 3 of the 8x8 MCU b / 3 (0 1 / 2 3 in the 16x16 area).
float sampleAt(int b, int x, int y) {
    if (full444()) {
        const int m = b / 3, c = b - 3 * m;
        const int i = ((m >> 1) * 8 + y) * 16 + (m & 1) * 8 + x;
        return c == 0 ? sY[i] : (c == 1 ? sCb[i] : sCr[i]);
    }
    if (b < 4) return sY[((b >> 1) * 8 + y) * 16 + (b & 1) * 8 + x];
    return sC[(b - 4) * 64 + y * 8 + x];
}

bool isLuma(int b) { return full444() ? b % 3 == 0 : b < 4; }

// Where block b's coefficient i (zig-zag order) goes; -1 for a 4:4:4 MCU past the image.
int coefIndex(int b, int i) {
    const ivec2 g = ivec2(gl_WorkGroupID.xy);
    if (!full444()) return (g.y * j.size.z + g.x) * 384 + b * 64 + i;
    const int m = b / 3, c = b - 3 * m;
    const ivec2 mcu = g * 2 + ivec2(m & 1, m >> 1);
    if (mcu.x >= j.size.z || mcu.y >= j.size.w) return -1;
    return (mcu.y * j.size.z + mcu.x) * 192 + c * 64 + i;
}

void main() {
    const int t = int(gl_LocalInvocationIndex);
    const ivec2 l = ivec2(gl_LocalInvocationID.xy);
    // Past the right or bottom edge, repeat the last column/row (as libjpeg pads).
    const ivec2 p = min(ivec2(gl_WorkGroupID.xy) * 16 + l, j.size.xy - 1);
    const vec3 rgb = texelFetch(tInput, p, 0).rgb * 255.0;
    sY[t] = dot(rgb, vec3(0.299, 0.587, 0.114)) - 128.0;
    sCb[t] = dot(rgb, vec3(-0.168736, -0.331264, 0.5));  // level shift cancels the +128
    sCr[t] = dot(rgb, vec3(0.5, -0.418688, -0.081312));
    if (t < 64) {
        const int u = t >> 3, x = t & 7;
        sM[t] = (u == 0 ? 0.35355339 : 0.5) * cos(float((2 * x + 1) * u) * 0.19634954);
    }
    barrier();
    if (!full444() && t < 128) {
        const int i = t & 63;
        const int q = ((i >> 3) * 2) * 16 + (i & 7) * 2;
        sC[t] = t < 64 ? 0.25 * (sCb[q] + sCb[q + 1] + sCb[q + 16] + sCb[q + 17])
                       : 0.25 * (sCr[q] + sCr[q + 1] + sCr[q + 16] + sCr[q + 17]);
    }
    barrier();
    const int n = blockCount() * 64;
    for (int idx = t; idx < n; idx += 256) {
        const int b = idx >> 6, y = (idx >> 3) & 7, u = idx & 7;
        float s = 0.0;
        for (int x = 0; x < 8; ++x) s += sampleAt(b, x, y) * sM[u * 8 + x];
        sT[idx] = s;
    }
    barrier();
    for (int idx = t; idx < n; idx += 256) {
        const int b = idx >> 6, v = (idx >> 3) & 7, u = idx & 7;
        const int dst = coefIndex(b, int(zigzagOf[v * 8 + u]));
        if (dst < 0) continue;
        float s = 0.0;
        for (int y = 0; y < 8; ++y) s += sT[b * 64 + y * 8 + u] * sM[v * 8 + y];
        const int qi = (isLuma(b) ? 0 : 64) + v * 8 + u;
        coef[dst] = int(round(s * j.quant[qi >> 2][qi & 3]));
    }
}
