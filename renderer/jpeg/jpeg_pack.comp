// JPEG pass 3 of 5. Reads: kSsboJpegCodes. Writes: kSsboJpegScratch (each restart interval's
// blocks' codes joined, byte-stuffed (0xFF -> 0xFF 0x00), padded with 1 bits, followed by its RST
// marker unless it is the last) and its byte count into kSsboJpegSizes. One invocation per
// interval: joining moves whole code words, so the serial part is only the bytes.
layout(local_size_x = kJpegPackGroup) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegCodes) readonly buffer Codes { uint codes[]; };
layout(std430, binding = kSsboJpegScratch) writeonly buffer Scratch { uint scratch[]; };
layout(std430, binding = kSsboJpegSizes) buffer Sizes { uint sizes[]; };

uint gAcc = 0u, gBits = 0u, gWord = 0u, gBytes = 0u, gBase = 0u;

void pushByte(uint b) {
    gWord |= b << (8u * (gBytes & 3u));
    ++gBytes;
    if ((gBytes & 3u) == 0u) {
        scratch[gBase + (gBytes >> 2) - 1u] = gWord;
        gWord = 0u;
    }
}

void putBits(uint value, uint len) {  // len <= 16: gAcc never needs more than 23 bits
    gAcc = (gAcc << len) | (value & ((1u << len) - 1u));
    gBits += len;
    while (gBits >= 8u) {
        gBits -= 8u;
        const uint b = (gAcc >> gBits) & 0xFFu;
        pushByte(b);
        if (b == 0xFFu) pushByte(0u);  // byte stuffing
    }
}

void main() {
    const int interval = int(gl_GlobalInvocationID.x);
    const int intervals = j.coding.y;
    if (interval >= intervals) return;
    gBase = uint(interval * j.coding.z);
    const int perMcu = j.chroma.x != 0 ? 3 : 6;
    const int first = interval * j.coding.x * perMcu;
    const int last = min(first + j.coding.x * perMcu, j.coding.w * perMcu);
    for (int block = first; block < last; ++block) {
        const uint slot = uint(block) * uint(kJpegBlockWords + 1);
        const uint len = codes[slot];
        for (uint i = 0u; 32u * i < len; ++i) {
            const uint n = min(32u, len - 32u * i);  // bits of word i, from its top
            const uint w = codes[slot + 1u + i] >> (32u - n);
            if (n > 16u) {
                putBits(w >> (n - 16u), 16u);
                putBits(w, n - 16u);
            } else {
                putBits(w, n);
            }
        }
    }
    if (gBits > 0u) putBits(0xFFu, 8u - gBits);  // pad the interval to a byte with 1 bits
    if (interval + 1 < intervals) {
        pushByte(0xFFu);
        pushByte(0xD0u + uint(interval & 7));
    }
    if ((gBytes & 3u) != 0u) scratch[gBase + (gBytes >> 2)] = gWord;
    sizes[kJpegSizesHeaderWords + interval] = gBytes;
}
