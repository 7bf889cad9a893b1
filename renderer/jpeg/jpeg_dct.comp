// JPEG pass 1 of 4. Reads: the RGBA8 image at kTexInput (rows top-down). Writes: kSsboJpegCoef,
// 384 quantised coefficients per 16x16 MCU (Y00 Y01 Y10 Y11 Cb Cr, natural order). One workgroup
// per MCU: JFIF colour conversion, 2x2 chroma average, separable float DCT, quantisation.
layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = kTexInput) uniform sampler2D uSrc;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegCoef) writeonly buffer Coef { int coef[]; };

shared float sY[256];
shared float sCb[256];
shared float sCr[256];
shared float sC[128];  // downsampled Cb then Cr, 8x8 each
shared float sT[384];  // after the row transform
shared float sM[64];   // DCT basis: sM[u * 8 + x] = C(u) / 2 * cos((2x + 1) u pi / 16)

float sampleAt(int b, int x, int y) {
    if (b < 4) return sY[((b >> 1) * 8 + y) * 16 + (b & 1) * 8 + x];
    return sC[(b - 4) * 64 + y * 8 + x];
}

void main() {
    const int t = int(gl_LocalInvocationIndex);
    const ivec2 l = ivec2(gl_LocalInvocationID.xy);
    // Past the right or bottom edge, repeat the last column/row (as libjpeg pads).
    const ivec2 p = min(ivec2(gl_WorkGroupID.xy) * 16 + l, j.size.xy - 1);
    const vec3 rgb = texelFetch(uSrc, p, 0).rgb * 255.0;
    sY[t] = dot(rgb, vec3(0.299, 0.587, 0.114)) - 128.0;
    sCb[t] = dot(rgb, vec3(-0.168736, -0.331264, 0.5));  // level shift cancels the +128
    sCr[t] = dot(rgb, vec3(0.5, -0.418688, -0.081312));
    if (t < 64) {
        const int u = t >> 3, x = t & 7;
        sM[t] = (u == 0 ? 0.35355339 : 0.5) * cos(float((2 * x + 1) * u) * 0.19634954);
    }
    barrier();
    if (t < 128) {
        const int i = t & 63;
        const int q = ((i >> 3) * 2) * 16 + (i & 7) * 2;
        sC[t] = t < 64 ? 0.25 * (sCb[q] + sCb[q + 1] + sCb[q + 16] + sCb[q + 17])
                       : 0.25 * (sCr[q] + sCr[q + 1] + sCr[q + 16] + sCr[q + 17]);
    }
    barrier();
    for (int idx = t; idx < 384; idx += 256) {
        const int b = idx >> 6, y = (idx >> 3) & 7, u = idx & 7;
        float s = 0.0;
        for (int x = 0; x < 8; ++x) s += sampleAt(b, x, y) * sM[u * 8 + x];
        sT[idx] = s;
    }
    barrier();
    const int mcu = int(gl_WorkGroupID.y) * j.size.z + int(gl_WorkGroupID.x);
    for (int idx = t; idx < 384; idx += 256) {
        const int b = idx >> 6, v = (idx >> 3) & 7, u = idx & 7;
        float s = 0.0;
        for (int y = 0; y < 8; ++y) s += sT[b * 64 + y * 8 + u] * sM[v * 8 + y];
        const int qi = (b < 4 ? 0 : 64) + v * 8 + u;
        coef[mcu * 384 + idx] = int(round(s * j.quant[qi >> 2][qi & 3]));
    }
}
