// The Bodhi stream protocol as the client sees it (protocol/PROTOCOL.md is the reference):
// the little-endian "BODH" header of every binary frame (64 bytes in version 1, 72 in version 2,
// 100 in version 3, 104 since: its size is in every header), and the JSON text messages.

export const HEADER_MIN = 64;
export const FORMATS = ['jpeg', 'png', 'exr', 'h264'];
const MIME = { jpeg: 'image/jpeg', png: 'image/png', exr: 'image/x-exr', h264: 'video/h264' };
/** Header flag bits (version 2). */
export const FRAME_KEY = 1;
export const FRAME_VIDEO = 2;
/** Version 4: the marks of the echoed input's way through the server, at 72 (u32 µs each);
 *  version 3 had all but `read`, timed from the read. */
export const PATH_MARKS = ['read', 'applied', 'submitted', 'gpuDone', 'encoded', 'queued', 'writeStart'];
const PATH_OFFSET = 72;
const NO_PATH = 0xffffffff;
const V4_SIZE = PATH_OFFSET + 4 * PATH_MARKS.length + 4;
const V3_SIZE = V4_SIZE - 4;

/** µs after the echoed input reached the server for each of PATH_MARKS; null without one. */
function inputPath(v, headerSize) {
  if (headerSize < V3_SIZE) return null;
  if (v.getUint32(PATH_OFFSET, true) === NO_PATH) return null;
  const marks = headerSize >= V4_SIZE ? PATH_MARKS : PATH_MARKS.slice(1);
  const path = Object.fromEntries(marks.map((m, i) => [m, v.getUint32(PATH_OFFSET + 4 * i, true)]));
  return { read: 0, ...path };
}

/** µs the previous frame on this socket took from its first byte to its last; 0 without. */
function prevWrite(v, headerSize) {
  if (headerSize >= V4_SIZE) return v.getUint32(V4_SIZE - 4, true);
  return headerSize >= V3_SIZE ? v.getUint32(V3_SIZE - 4, true) : 0;
}

/** Parses the header of one binary WebSocket message; throws on a malformed one. */
export function parseFrame(buf) {
  if (buf.byteLength < HEADER_MIN) throw new Error(`frame too short (${buf.byteLength} bytes)`);
  const v = new DataView(buf);
  const magic = String.fromCharCode(v.getUint8(0), v.getUint8(1), v.getUint8(2), v.getUint8(3));
  if (magic !== 'BODH') throw new Error(`bad frame magic ${JSON.stringify(magic)}`);
  const headerSize = v.getUint16(6, true);
  if (headerSize < HEADER_MIN || headerSize > buf.byteLength) throw new Error(`bad header size ${headerSize}`);
  const payloadBytes = v.getUint32(52, true);
  const format = FORMATS[v.getUint8(25)] ?? 'jpeg';
  return {
    version: v.getUint16(4, true),
    headerSize,
    // u64 fields: frame ids and sequence numbers stay far below 2^53 in practice.
    frameId: Number(v.getBigUint64(8, true)),
    inputSeq: Number(v.getBigUint64(16, true)),
    stageIndex: v.getUint8(24),
    format,
    mime: MIME[format],
    stageCount: v.getUint16(26, true),
    width: v.getUint32(28, true),
    height: v.getUint32(32, true),
    gpuMs: v.getFloat32(36, true),
    readbackMs: v.getFloat32(40, true),
    encodeMs: v.getFloat32(44, true),
    renderMs: v.getFloat32(48, true),
    payloadBytes,
    serverTimeUs: Number(v.getBigUint64(56, true)),
    // Version 1 had no flags: every frame was an image, decodable alone.
    flags: headerSize >= 72 ? v.getUint32(64, true) : FRAME_KEY,
    bitrateKbps: headerSize >= 72 ? v.getUint32(68, true) : 0,
    inputPathUs: inputPath(v, headerSize),
    // The previous frame on this socket: µs from its first byte handed to the socket to its last.
    prevWriteUs: prevWrite(v, headerSize),
    payload: new Uint8Array(buf, headerSize, Math.min(payloadBytes, buf.byteLength - headerSize)),
  };
}

/**
 * Groups the per-stage messages of one frame id. A frame is complete when `stageCount` stages
 * arrived; a newer frame id abandons an incomplete older one (the server's mailbox is latest-wins).
 */
export class FrameAssembler {
  constructor(onFrame) {
    this.onFrame = onFrame;
    this.current = null;
    this.lastCompleted = -1;
    this.abandoned = 0;
  }
  push(f) {
    if (f.frameId <= this.lastCompleted) return;
    if (!this.current || this.current.frameId !== f.frameId) {
      if (this.current && f.frameId < this.current.frameId) return;
      if (this.current) this.abandoned++;
      this.current = { frameId: f.frameId, stageCount: f.stageCount, stages: new Map() };
    }
    this.current.stages.set(f.stageIndex, f);
    if (this.current.stages.size >= this.current.stageCount) {
      const done = this.current;
      this.current = null;
      this.lastCompleted = done.frameId;
      this.onFrame(done);
    }
  }
  reset() {
    this.current = null;
    this.lastCompleted = -1;
  }
}

/** Prometheus text -> {pass: {sum (ms), count}} for bodhi_pass_gpu_seconds (GET /metrics). */
export function parsePassMetrics(text) {
  const out = {};
  const re = /^bodhi_pass_gpu_seconds_(sum|count)\{pass="([^"]+)"\}\s+([0-9.eE+-]+)/gm;
  for (let m; (m = re.exec(text));) {
    const p = (out[m[2]] ??= { sum: 0, count: 0 });
    p[m[1]] = m[1] === 'sum' ? Number(m[3]) * 1000 : Number(m[3]);
  }
  return out;
}
