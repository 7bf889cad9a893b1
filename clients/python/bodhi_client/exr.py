"""A small OpenEXR reader: single-part scan-line files, uncompressed, RLE, ZIPS or ZIP.

The server writes every raw stage as a scan-line EXR with four FLOAT channels (R, G, B, A) and
ZIP compression (codec/ImageCodec.cpp). Reading it here, with zlib from the standard library and
numpy, returns the very floats the server wrote, bit for bit, without a compiled dependency.
Other compressions (PIZ, PXR24, B44, DWA) and tiled, deep or multi-part files are refused with
an error that names what the file uses.
"""
from __future__ import annotations

import os
import struct
import zlib

import numpy as np

MAGIC = 20000630
# Channel pixel types: OpenEXR's UINT, HALF, FLOAT.
_PIXEL_TYPES = {0: np.dtype("<u4"), 1: np.dtype("<f2"), 2: np.dtype("<f4")}
_COMPRESSIONS = {0: "none", 1: "rle", 2: "zips", 3: "zip", 4: "piz", 5: "pxr24", 6: "b44",
                 7: "b44a", 8: "dwaa", 9: "dwab"}
_LINES_PER_BLOCK = {"none": 1, "rle": 1, "zips": 1, "zip": 16}
# Bounds so a hostile file costs a bounded amount of memory before it is refused.
MAX_SIDE = 65536
MAX_PIXELS = 1 << 28
MAX_BYTES = 1 << 31  # all channels' pixels together


class ExrError(ValueError):
    """The bytes are not an EXR this reader can decode; the message says why."""


class ExrImage:
    """A decoded EXR: `channels` maps each channel name to a (height, width) array in its own
    pixel type (float32 for FLOAT, float16 for HALF, uint32 for UINT), rows top-down."""

    def __init__(self, width, height, origin, channels, compression):
        self.width = width
        self.height = height
        self.origin = origin          # the data window's (x, y) minimum
        self.channels = channels
        self.compression = compression

    def rgba(self):
        """(height, width, 4) float32 in R, G, B, A order, as the server's own decoder returns it:
        a missing colour channel is 0, a missing A is 1."""
        out = np.zeros((self.height, self.width, 4), np.float32)
        for i, name in enumerate("RGBA"):
            ch = self.channels.get(name)
            if ch is None:
                if name == "A":
                    out[..., 3] = 1.0
                continue
            out[..., i] = ch.astype(np.float32, copy=False)
        return out


def _read_attributes(data, pos):
    attrs = {}
    while True:
        end = data.find(b"\0", pos)
        if end < 0:
            raise ExrError("truncated header")
        name = data[pos:end].decode("latin-1")
        pos = end + 1
        if not name:
            return attrs, pos
        end = data.find(b"\0", pos)
        if end < 0:
            raise ExrError("truncated header")
        kind = data[pos:end].decode("latin-1")
        pos = end + 1
        if pos + 4 > len(data):
            raise ExrError("truncated header")
        (size,) = struct.unpack_from("<i", data, pos)
        pos += 4
        if size < 0 or pos + size > len(data):
            raise ExrError(f"attribute {name!r} runs past the end of the file")
        attrs[name] = (kind, data[pos:pos + size])
        pos += size


def _channels(value):
    out, pos = [], 0
    while pos < len(value) and value[pos] != 0:
        end = value.index(b"\0", pos)
        name = value[pos:end].decode("latin-1")
        pos = end + 1
        ptype, _linear, xs, ys = struct.unpack_from("<iB3xii", value, pos)
        pos += 16
        if ptype not in _PIXEL_TYPES:
            raise ExrError(f"channel {name!r} has unknown pixel type {ptype}")
        if xs != 1 or ys != 1:
            raise ExrError(f"channel {name!r} is subsampled ({xs}x{ys}); not supported")
        out.append((name, _PIXEL_TYPES[ptype]))
    return out


def _undo_predictor_and_interleave(raw):
    """ZIP and RLE store bytes delta-coded and split into even and odd halves (OpenEXR's
    predictor and interleave); this undoes both."""
    t = np.frombuffer(raw, np.uint8)
    if t.size == 0:
        return b""
    d = t - np.uint8(128)
    d[0] = t[0]
    t = np.cumsum(d, dtype=np.uint8)
    half = (t.size + 1) // 2
    out = np.empty_like(t)
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return out.tobytes()


def _rle_decode(data, expected):
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        count = struct.unpack_from("<b", data, i)[0]
        i += 1
        if count < 0:
            out += data[i:i - count]
            i -= count
        else:
            if i >= n:
                raise ExrError("RLE run past the end of a block")
            out += bytes([data[i]]) * (count + 1)
            i += 1
        if len(out) > expected:
            raise ExrError("RLE block decodes to more bytes than its lines hold")
    return bytes(out)


def read_exr(data) -> ExrImage:
    """Decodes EXR bytes (or a path to an EXR file)."""
    if isinstance(data, (str, os.PathLike)):
        with open(data, "rb") as f:
            data = f.read()
    data = bytes(data)
    if len(data) < 8:
        raise ExrError("too short for an EXR")
    magic, version = struct.unpack_from("<ii", data, 0)
    if magic != MAGIC:
        raise ExrError("not an EXR (bad magic number)")
    if version & 0xFF != 2:
        raise ExrError(f"EXR version {version & 0xFF}; only version 2 is read")
    if version & 0x200:
        raise ExrError("tiled EXR; only scan-line files are read")
    if version & 0x1800:
        raise ExrError("deep or multi-part EXR; only single-part scan-line files are read")
    attrs, pos = _read_attributes(data, 8)
    for required in ("channels", "compression", "dataWindow"):
        if required not in attrs:
            raise ExrError(f"header has no {required!r} attribute")
    # Each line holds the channels in the order the channel list names them (sorted by name).
    channels = _channels(attrs["channels"][1])
    comp_id = attrs["compression"][1][0]
    compression = _COMPRESSIONS.get(comp_id, f"unknown ({comp_id})")
    if compression not in _LINES_PER_BLOCK:
        raise ExrError(f"EXR compression {compression!r}; this reader reads "
                       + ", ".join(_LINES_PER_BLOCK))
    x0, y0, x1, y1 = struct.unpack("<iiii", attrs["dataWindow"][1][:16])
    width, height = x1 - x0 + 1, y1 - y0 + 1
    if not (1 <= width <= MAX_SIDE and 1 <= height <= MAX_SIDE and width * height <= MAX_PIXELS):
        raise ExrError(f"EXR of {width}x{height} is outside the reader's limits")
    lines = _LINES_PER_BLOCK[compression]
    blocks = (height + lines - 1) // lines
    if pos + 8 * blocks > len(data):
        raise ExrError("offset table runs past the end of the file")
    offsets = struct.unpack_from(f"<{blocks}Q", data, pos)
    line_bytes = sum(width * dt.itemsize for _, dt in channels)
    if line_bytes * height > MAX_BYTES:
        raise ExrError(f"EXR of {width}x{height} with {len(channels)} channels is over the "
                       f"reader's {MAX_BYTES >> 20} MiB")
    planes = {name: np.empty((height, width), dt) for name, dt in channels}
    for offset in offsets:
        if offset + 8 > len(data):
            raise ExrError("a block offset points past the end of the file")
        y, size = struct.unpack_from("<ii", data, offset)
        start = offset + 8
        if size < 0 or start + size > len(data):
            raise ExrError("a block runs past the end of the file")
        row = y - y0
        if row < 0 or row >= height or row % lines:
            raise ExrError(f"a block starts at line {y}, outside the data window")
        count = min(lines, height - row)
        expected = count * line_bytes
        block = data[start:start + size]
        if compression != "none" and size < expected:
            # A block that would not shrink is stored as it is, in every compression.
            if compression == "rle":
                block = _rle_decode(block, expected)
            else:
                try:
                    # At most one byte more than the lines hold: a bomb stops there.
                    block = zlib.decompressobj().decompress(block, expected + 1)
                except zlib.error as e:
                    raise ExrError(f"block at line {y}: {e}") from None
            block = _undo_predictor_and_interleave(block)
        if len(block) != expected:
            raise ExrError(f"block at line {y} holds {len(block)} bytes, its lines need "
                           f"{expected}")
        # Within a block: line by line, and in each line every channel's pixels in turn.
        lines_u8 = np.frombuffer(block, np.uint8).reshape(count, line_bytes)
        p = 0
        for name, dt in channels:
            n = width * dt.itemsize
            planes[name][row:row + count] = lines_u8[:, p:p + n].copy().view(dt)
            p += n
    return ExrImage(width, height, (x0, y0), planes, compression)
