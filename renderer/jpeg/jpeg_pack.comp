// JPEG pass 4 of 6. Reads: kSsboJpegCodes, kSsboJpegStuff. Writes: kSsboJpegScratch, each
// restart interval's stream (jpeg_stream.glsl) byte-stuffed (0xFF -> 0xFF 0x00) and followed by
// its RST marker unless it is the last, and its byte count into kSsboJpegSizes. One invocation
// per block: the block's stuffed bytes start where the counts of the blocks before it in its
// interval say; it writes every scratch word that starts among them (reading on into the next
// blocks' bytes for the word's last ones), so each word has one writer.
layout(local_size_x = kJpegBlockGroup) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
#include "jpeg_stream.glsl"
layout(std430, binding = kSsboJpegStuff) readonly buffer Stuff { uint stuff[]; };
layout(std430, binding = kSsboJpegScratch) writeonly buffer Scratch { uint scratch[]; };
layout(std430, binding = kSsboJpegSizes) writeonly buffer Sizes { uint sizes[]; };

uint stuffedBytes(int block) { return (stuff[block] >> 16) + (stuff[block] & 0xFFFFu); }

void main() {
    const int block = int(gl_GlobalInvocationID.x);
    const int blocks = j.coding.w * (j.chroma.x != 0 ? 3 : 6);
    if (block >= blocks) return;
    int first, end;
    intervalOf(block, blocks, first, end);
    const int interval = first / kJpegRestartBlocks;
    const bool marker = interval + 1 < j.coding.y;
    // Where this block's stuffed bytes start and end, and where the interval's stream ends.
    uint from = 0u, total = 0u;
    for (int k = first; k < end; ++k) {
        if (k == block) from = total;
        total += stuffedBytes(k);
    }
    const uint to = block + 1 == end ? total + (marker ? 2u : 0u) : from + stuffedBytes(block);
    if (block + 1 == end) sizes[kJpegSizesHeaderWords + interval] = total + (marker ? 2u : 0u);
    uint word = (from + 3u) >> 2;
    if (4u * word >= to) return;
    // Walk the stuffed stream from this block's first byte to the first word it writes, then
    // write words until one starts past its bytes.
    const uint start = bitStart(first, block);
    StreamCursor c = StreamCursor(block, end, start);
    uint u = (start + 7u) >> 3;  // the next unstuffed byte
    bool zero = false;           // a stuffing 0x00 is due before it
    const uint base = uint(interval * j.coding.z);
    for (uint pos = from; 4u * word < to; ++word) {
        uint w = 0u;
        for (; pos < 4u * word + 4u; ++pos) {
            uint b;
            if (pos >= total) {
                b = pos == total ? 0xFFu : 0xD0u + uint(interval & 7);  // RST (or unused)
            } else if (zero) {
                b = 0u;
                zero = false;
            } else {
                b = streamByte(c, u++);
                zero = b == 0xFFu;
            }
            if (pos >= 4u * word) w |= b << (8u * (pos & 3u));
        }
        scratch[base + word] = w;
    }
}
