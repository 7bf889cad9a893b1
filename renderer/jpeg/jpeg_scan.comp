// JPEG pass 5 of 6. Reads and writes kSsboJpegSizes: interval byte counts become exclusive
// offsets; writes the total byte count and the gather pass's indirect dispatch there, and the
// total into word 0 of kSsboJpegOut (what the CPU reads first). One workgroup.
layout(local_size_x = kJpegScanThreads) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegSizes) buffer Sizes { uint sizes[]; };
layout(std430, binding = kSsboJpegOut) writeonly buffer Out { uint outWords[]; };

shared uint sPart[kJpegScanThreads];

void main() {
    const uint n = uint(j.coding.y);
    const uint t = gl_LocalInvocationIndex;
    const uint per = (n + uint(kJpegScanThreads) - 1u) / uint(kJpegScanThreads);
    const uint b = min(t * per, n), e = min(b + per, n);
    const uint h = uint(kJpegSizesHeaderWords);
    uint sum = 0u;
    for (uint i = b; i < e; ++i) sum += sizes[h + i];
    sPart[t] = sum;
    barrier();
    for (uint d = 1u; d < uint(kJpegScanThreads); d <<= 1) {
        const uint v = t >= d ? sPart[t - d] : 0u;
        barrier();
        sPart[t] += v;
        barrier();
    }
    uint run = sPart[t] - sum;
    for (uint i = b; i < e; ++i) {
        const uint size = sizes[h + i];
        sizes[h + i] = run;
        run += size;
    }
    if (t == uint(kJpegScanThreads) - 1u) {
        const uint total = sPart[t];
        sizes[0] = total;
        sizes[1] = ((total + 3u) / 4u + uint(kJpegGatherGroup) - 1u) / uint(kJpegGatherGroup);
        sizes[2] = 1u;
        sizes[3] = 1u;
        outWords[0] = total;
    }
}
