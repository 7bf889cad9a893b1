// JPEG pass 6 of 6. Reads: kSsboJpegScratch and the offsets in kSsboJpegSizes. Writes: the
// entropy-coded segment, intervals back to back, into kSsboJpegOut after its header words (the
// host-visible buffer: only these bytes cross the bus). One invocation per output word, each
// finding its intervals by binary search over the offsets.
layout(local_size_x = kJpegGatherGroup) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegScratch) readonly buffer Scratch { uint scratch[]; };
layout(std430, binding = kSsboJpegSizes) readonly buffer Sizes { uint sizes[]; };
layout(std430, binding = kSsboJpegOut) writeonly buffer Out { uint outWords[]; };

uint offsetOf(uint i) { return sizes[uint(kJpegSizesHeaderWords) + i]; }

void main() {
    const uint w = gl_GlobalInvocationID.x;
    const uint total = sizes[0];
    const uint pos = w * 4u;
    if (pos >= total) return;
    const uint n = uint(j.coding.y);
    // Largest i with offset(i) <= pos (offsets increase strictly: no interval is empty).
    uint lo = 0u, hi = n - 1u;
    while (lo < hi) {
        const uint mid = (lo + hi + 1u) >> 1;
        if (offsetOf(mid) <= pos) lo = mid;
        else hi = mid - 1u;
    }
    uint i = lo;
    uint word = 0u;
    for (uint k = 0u; k < 4u && pos + k < total; ++k) {
        const uint p = pos + k;
        while (i + 1u < n && offsetOf(i + 1u) <= p) ++i;
        const uint local = p - offsetOf(i);
        const uint s = scratch[i * uint(j.coding.z) + (local >> 2)];
        word |= ((s >> (8u * (local & 3u))) & 0xFFu) << (8u * k);
    }
    outWords[uint(kJpegOutHeaderWords) + w] = word;
}
