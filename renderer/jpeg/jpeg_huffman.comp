// JPEG pass 2 of 4. Reads: kSsboJpegCoef, kSsboJpegTables. Writes: kSsboJpegScratch (each
// restart interval's entropy-coded bytes, byte-stuffed, padded with 1 bits, followed by its RST
// marker unless it is the last) and its byte count into kSsboJpegSizes. One invocation per
// interval: the DC predictors restart at every interval, so intervals code independently.
layout(local_size_x = kJpegHuffmanGroup) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegCoef) readonly buffer Coef { int coef[]; };
// (length << 16) | code per symbol: DC luma, AC luma, DC chroma, AC chroma; then zig-zag order.
layout(std430, binding = kSsboJpegTables) readonly buffer Tables {
    uint huff[1024];
    uint zigzag[64];
};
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

void putSymbol(int table, uint symbol) {
    const uint h = huff[table * 256 + int(symbol)];
    putBits(h & 0xFFFFu, h >> 16);
}

uint category(int v) { return v == 0 ? 0u : uint(findMSB(abs(v)) + 1); }

void putBlock(int base, int dcTable, inout int pred) {
    const int dc = coef[base];
    const int diff = dc - pred;
    pred = dc;
    const uint cat = category(diff);
    putSymbol(dcTable, cat);
    if (cat > 0u) putBits(uint(diff < 0 ? diff - 1 : diff), cat);
    uint run = 0u;
    for (int k = 1; k < 64; ++k) {
        const int v = coef[base + int(zigzag[k])];
        if (v == 0) {
            ++run;
            continue;
        }
        while (run > 15u) {
            putSymbol(dcTable + 1, 0xF0u);  // ZRL
            run -= 16u;
        }
        const uint c = category(v);
        putSymbol(dcTable + 1, (run << 4) | c);
        putBits(uint(v < 0 ? v - 1 : v), c);
        run = 0u;
    }
    if (run > 0u) putSymbol(dcTable + 1, 0u);  // EOB
}

void main() {
    const int interval = int(gl_GlobalInvocationID.x);
    const int intervals = j.coding.y;
    if (interval >= intervals) return;
    gBase = uint(interval * j.coding.z);
    const int first = interval * j.coding.x;
    const int last = min(first + j.coding.x, j.coding.w);
    int predY = 0, predCb = 0, predCr = 0;
    // 4:2:0: four luma blocks, then Cb and Cr; 4:4:4: one of each (jpeg_dct.comp's layout).
    const int lumaBlocks = j.chroma.x != 0 ? 1 : 4;
    const int mcuCoefs = (lumaBlocks + 2) * 64;
    for (int m = first; m < last; ++m) {
        const int base = m * mcuCoefs;
        for (int b = 0; b < lumaBlocks; ++b) putBlock(base + b * 64, 0, predY);
        putBlock(base + lumaBlocks * 64, 2, predCb);
        putBlock(base + lumaBlocks * 64 + 64, 2, predCr);
    }
    if (gBits > 0u) putBits(0xFFu, 8u - gBits);  // pad the interval to a byte with 1 bits
    if (interval + 1 < intervals) {
        pushByte(0xFFu);
        pushByte(0xD0u + uint(interval & 7));
    }
    if ((gBytes & 3u) != 0u) scratch[gBase + (gBytes >> 2)] = gWord;
    sizes[kJpegSizesHeaderWords + interval] = gBytes;
}
