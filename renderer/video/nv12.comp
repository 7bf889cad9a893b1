// NV12 pass: the final stage as the H.264 encoders take it, so 1.5 bytes a pixel leave the GPU
// instead of 4. Reads: the RGBA8 view at kTexInput (sRGB-encoded, rows top-down). Writes:
// kSsboNv12Out, codec/Yuv.h's NV12 layout (luma rows of uStrideWords words, then the interleaved
// CbCr rows), straight into the host-visible readback buffer. One invocation per 4x2 pixels: two
// luma words and one word of two Cb/Cr pairs. BT.709 limited range; the YUV_* constants come
// from codec/Yuv.h (Nv12Pass.cpp defines them), so the CPU converter and this agree.
layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = kSsboNv12Out) writeonly buffer Nv12 { uint words[]; };
uniform int uWidth;
uniform int uHeight;
uniform int uStrideWords;

const vec3 kLumaWeights = vec3(YUV_KR, 1.0 - YUV_KR - YUV_KB, YUV_KB);

uint code(float v) { return uint(clamp(floor(v + 0.5), 0.0, 255.0)); }

void main() {
    const ivec2 g = ivec2(gl_GlobalInvocationID.xy);
    if (g.x >= uStrideWords || g.y >= uHeight / 2) return;
    vec3 px[2][4];
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 4; ++c)
            px[r][c] = texelFetch(tInput, ivec2(min(g.x * 4 + c, uWidth - 1), g.y * 2 + r), 0).rgb;
    for (int r = 0; r < 2; ++r) {
        uint word = 0u;
        for (int c = 0; c < 4; ++c)
            word |= code(YUV_LUMA_OFFSET + YUV_LUMA_SCALE * dot(kLumaWeights, px[r][c])) << (8 * c);
        words[(g.y * 2 + r) * uStrideWords + g.x] = word;
    }
    uint chroma = 0u;
    for (int b = 0; b < 2; ++b) {
        const vec3 avg = 0.25 * (px[0][2 * b] + px[0][2 * b + 1] + px[1][2 * b] + px[1][2 * b + 1]);
        const float y = dot(kLumaWeights, avg);
        const float cb = YUV_CHROMA_OFFSET + YUV_CHROMA_SCALE * (avg.b - y) / (2.0 * (1.0 - YUV_KB));
        const float cr = YUV_CHROMA_OFFSET + YUV_CHROMA_SCALE * (avg.r - y) / (2.0 * (1.0 - YUV_KR));
        chroma |= (code(cb) | (code(cr) << 8)) << (16 * b);
    }
    words[uHeight * uStrideWords + g.y * uStrideWords + g.x] = chroma;
}
