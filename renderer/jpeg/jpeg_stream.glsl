// The bytes of one restart interval as jpeg_stuff.comp and jpeg_pack.comp read them: its blocks'
// codes (kSsboJpegCodes, jpeg_huffman.comp's) back to back, padded with 1 bits to a byte. Block
// k of an interval owns the bytes whose first bit lies in its code; a byte may take bits from up
// to three blocks (a block's code is at least 4 bits). Every interval has kJpegRestartBlocks
// blocks but the image's last.
layout(std430, binding = kSsboJpegCodes) readonly buffer Codes { uint codes[]; };

uint codeSlot(int block) { return uint(block) * uint(kJpegBlockWords + 1); }
uint codeBits(int block) { return codes[codeSlot(block)]; }

// n <= 8 bits of `block`'s code from bit `at` (MSB-first), n <= its length - at.
uint blockBits(int block, uint at, uint n) {
    const uint base = codeSlot(block) + 1u, w = at >> 5, shift = at & 31u;
    uint v = codes[base + w] << shift;
    if (shift + n > 32u) v |= codes[base + w + 1u] >> (32u - shift);
    return v >> (32u - n);
}

// A reader of an interval's byte stream, blocks [first, end): block `block`, whose code starts
// at bit `blockStart` of the interval; bits past the last block's code read as 1.
struct StreamCursor {
    int block, end;
    uint blockStart;
};

// Byte u of the interval (bits 8u .. 8u + 7), moving the cursor forward (u never decreases).
uint streamByte(inout StreamCursor c, uint u) {
    uint p = 8u * u, value = 0u, need = 8u;
    while (need > 0u) {
        while (c.block < c.end && p >= c.blockStart + codeBits(c.block)) {
            c.blockStart += codeBits(c.block);
            ++c.block;
        }
        if (c.block >= c.end) {  // the padding
            value = (value << need) | ((1u << need) - 1u);
            break;
        }
        const uint at = p - c.blockStart, n = min(need, codeBits(c.block) - at);
        value = (value << n) | blockBits(c.block, at, n);
        need -= n;
        p += n;
    }
    return value;
}

// The interval of `block`: its first block and one past its last.
void intervalOf(int block, int blocks, out int first, out int end) {
    first = block - block % kJpegRestartBlocks;
    end = min(first + kJpegRestartBlocks, blocks);
}

// Bit where `block`'s code starts in its interval.
uint bitStart(int first, int block) {
    uint s = 0u;
    for (int k = first; k < block; ++k) s += codeBits(k);
    return s;
}
