// Shadow moments from the compute-rasterised light depth (ShadowMomentsPass, compute path).
// Reads: the depth buffer (ordered linear light depth per texel). Writes: RG32F (VSM) or RGBA32F
// (EVSM, the BODHI_MOMENTS4 build) moments by the same shadowMomentsFromDepth() (ShadingMath.h)
// shadow_moments.frag calls, those of depth 1 (fully lit) where empty.
// The derivatives come from the neighbouring texels, on the side whose depth is closer: across a
// silhouette the other side belongs to another surface and would fake a huge variance.
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(std430, binding = kSsboVis) readonly buffer Depth { uint depthBits[]; };
#ifdef BODHI_MOMENTS4
layout(binding = kImgOut, rgba32f) writeonly uniform image2D oMoments;
#else
layout(binding = kImgOut, rg32f) writeonly uniform image2D oMoments;
#endif

float depthFromBits(uint b) {
    return uintBitsToFloat((b & 0x80000000u) != 0u ? (b & 0x7FFFFFFFu) : ~b);
}

float texelDepth(ivec2 p, ivec2 size, out bool valid) {
    valid = false;
    if (p.x < 0 || p.y < 0 || p.x >= size.x || p.y >= size.y) return 0.0;
    uint b = depthBits[uint(p.y) * uint(size.x) + uint(p.x)];
    valid = b != kVisEmpty;
    return valid ? depthFromBits(b) : 0.0;
}

// One-sided differences, the smaller of the two where both neighbours are surface.
float slope(float d, ivec2 p, ivec2 step, ivec2 size) {
    bool va, vb;
    float a = texelDepth(p + step, size, va) - d;
    float b = d - texelDepth(p - step, size, vb);
    if (va && vb) return abs(a) < abs(b) ? a : b;
    return va ? a : (vb ? b : 0.0);
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(oMoments);
    if (p.x >= size.x || p.y >= size.y) return;
    bool valid;
    float d = texelDepth(p, size, valid);
    if (!valid) {
        vec4 far = shadowMomentsFromDepth(1.0, 0.0, 0.0, u.shadowFilter, u.evsmExponent);
        imageStore(oMoments, p, far);
        return;
    }
    float dx = slope(d, p, ivec2(1, 0), size), dy = slope(d, p, ivec2(0, 1), size);
    imageStore(oMoments, p, shadowMomentsFromDepth(d, dx, dy, u.shadowFilter, u.evsmExponent));
}
