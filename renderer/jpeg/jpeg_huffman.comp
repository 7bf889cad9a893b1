// JPEG pass 2 of 6. Reads: kSsboJpegCoef (each block in zig-zag order), the Huffman codes of
// kSsboJpegTables. Writes: kSsboJpegCodes, each block's code (DC difference, AC run/size symbols,
// EOB) as a bit count and MSB-first words, before byte stuffing. One invocation per 8x8 block:
// a block's DC difference needs only the previous block's quantised DC, which pass 1 wrote (the
// predictors restart at every restart interval). Many small invocations, no shared memory: the
// coding loop is a chain of dependent loads; with one invocation per interval (64 warps at
// 1080p) the whole encoder took 0.59 ms on an H100, against 0.16 now (docs/benchmarks.md).
layout(local_size_x = kJpegBlockGroup) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
layout(std430, binding = kSsboJpegCoef) readonly buffer Coef { int coef[]; };
// (length << 16) | code per symbol: DC luma, AC luma, DC chroma, AC chroma.
layout(std430, binding = kSsboJpegTables) readonly buffer Tables { uint huff[1024]; };
layout(std430, binding = kSsboJpegCodes) writeonly buffer Codes { uint codes[]; };

uint gCur = 0u, gFill = 0u, gWord = 0u, gBits = 0u;

void putBits(uint value, uint len) {  // len <= 16
    value &= (1u << len) - 1u;
    const uint room = 32u - gFill;
    if (len < room) {
        gCur |= value << (room - len);
        gFill += len;
    } else {
        codes[gWord++] = gCur | (value >> (len - room));
        gFill = len - room;
        gCur = gFill == 0u ? 0u : value << (32u - gFill);
    }
    gBits += len;
}

void putSymbol(int table, uint symbol) {
    const uint h = huff[table * 256 + int(symbol)];
    putBits(h & 0xFFFFu, h >> 16);
}

uint category(int v) { return v == 0 ? 0u : uint(findMSB(abs(v)) + 1); }

void main() {
    const int block = int(gl_GlobalInvocationID.x);
    // 4:2:0: four luma blocks, then Cb and Cr; 4:4:4: one of each (jpeg_dct.comp's layout).
    const int lumaBlocks = j.chroma.x != 0 ? 1 : 4;
    const int perMcu = lumaBlocks + 2;
    if (block >= j.coding.w * perMcu) return;
    const int mcu = block / perMcu, b = block - mcu * perMcu;
    const bool luma = b < lumaBlocks, startsInterval = mcu % j.coding.x == 0;
    // The DC predictor: the previous luma block (the last of the MCU before when this is an
    // MCU's first), or the same chroma block of the MCU before; 0 at an interval's start.
    int prev = -1;
    if (luma && b > 0) prev = block - 1;
    else if (!startsInterval) prev = luma ? block - perMcu + lumaBlocks - 1 : block - perMcu;
    const int base = block * 64, dcTable = luma ? 0 : 2;
    const uint slot = uint(block) * uint(kJpegBlockWords + 1);
    gWord = slot + 1u;

    const int diff = coef[base] - (prev >= 0 ? coef[prev * 64] : 0);
    const uint cat = category(diff);
    putSymbol(dcTable, cat);
    if (cat > 0u) putBits(uint(diff < 0 ? diff - 1 : diff), cat);
    uint run = 0u;
    for (int k = 1; k < 64; ++k) {
        const int v = coef[base + k];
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
    if (gFill > 0u) codes[gWord] = gCur;
    codes[slot] = gBits;
}
