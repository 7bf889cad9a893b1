// JPEG pass 3 of 6. Reads: kSsboJpegCodes. Writes: kSsboJpegStuff, per block the bytes it owns
// in its restart interval's stream (jpeg_stream.glsl) and how many of them are 0xFF, which byte
// stuffing follows with a 0x00: (owned << 16) | ffs. One invocation per block, so that the pack
// pass can place every block's bytes without a serial walk of its interval.
layout(local_size_x = kJpegBlockGroup) in;
layout(std140, binding = kUboJpeg) uniform JpegBlock { JpegParams j; };
#include "jpeg_stream.glsl"
layout(std430, binding = kSsboJpegStuff) writeonly buffer Stuff { uint stuff[]; };

void main() {
    const int block = int(gl_GlobalInvocationID.x);
    const int blocks = j.coding.w * (j.chroma.x != 0 ? 3 : 6);
    if (block >= blocks) return;
    int first, end;
    intervalOf(block, blocks, first, end);
    const uint start = bitStart(first, block), stop = start + codeBits(block);
    StreamCursor c = StreamCursor(block, end, start);
    uint owned = 0u, ffs = 0u;
    for (uint u = (start + 7u) >> 3; 8u * u < stop; ++u) {
        ++owned;
        ffs += uint(streamByte(c, u) == 0xFFu);
    }
    stuff[block] = (owned << 16) | ffs;
}
