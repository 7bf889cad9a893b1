// H.264 frames (format 3) through WebCodecs: one VideoDecoder per stream, configured from the
// SPS in front of the first key frame (the codec string avc1.PPCCLL is its profile, constraint
// and level bytes), fed every access unit in order: a skipped unit would corrupt the ones after
// it, so decoding never drops, only painting does. A decoder error, or a unit that arrives before
// any key frame, asks the server for a key frame (the caller's `askKeyframe`).

/** The codec string of an Annex B access unit's SPS (NAL type 7), or null without one. */
export function avcCodecString(bytes) {
  for (let i = 0; i + 6 < bytes.length; i++) {
    if (bytes[i] === 0 && bytes[i + 1] === 0 && bytes[i + 2] === 1 && (bytes[i + 3] & 0x1f) === 7) {
      const hex = (b) => b.toString(16).padStart(2, '0');
      return `avc1.${hex(bytes[i + 4])}${hex(bytes[i + 5])}${hex(bytes[i + 6])}`;
    }
  }
  return null;
}

/** Whether this browser decodes the stream the server sends (High profile, 1080p-class level). */
export async function videoSupported() {
  if (typeof VideoDecoder === 'undefined') return false;
  try {
    const r = await VideoDecoder.isConfigSupported({ codec: 'avc1.640028', optimizeForLatency: true });
    return !!r.supported;
  } catch {
    return false;
  }
}

export class VideoStream {
  /** askKeyframe(): sends {"type":"keyframe"}; onError(message): shown to the user. */
  constructor({ askKeyframe, onError }) {
    this.askKeyframe = askKeyframe;
    this.onError = onError;
    this.decoder = null;
    this.codec = null;
    this.waiting = new Map(); // timestamp -> {resolve, reject, at}
    this.next = 0;
    this.decodeMs = 0; // the last unit's, from decode() to its picture
    this.units = 0;
    this.keyAsked = false;
  }

  /**
   * Queues one unit (a parsed frame message, format h264) and returns a promise of its picture
   * as an ImageBitmap (null when it could not be decoded). Call for every unit, in order.
   */
  decode(f) {
    const key = (f.flags & 1) !== 0;
    if (key) {
      const codec = avcCodecString(f.payload);
      if (codec && (codec !== this.codec || !this.decoder || this.decoder.state === 'closed')) this.open(codec);
      this.keyAsked = false;
    }
    if (!this.decoder || this.decoder.state !== 'configured') {
      this.requestKey();
      return Promise.resolve(null);
    }
    const timestamp = this.next++;
    const picture = new Promise((resolve, reject) => this.waiting.set(timestamp, { resolve, reject, at: performance.now() }));
    try {
      this.decoder.decode(new EncodedVideoChunk({ type: key ? 'key' : 'delta', timestamp, data: f.payload }));
      this.units++;
    } catch (e) {
      this.fail(e);
    }
    return picture.catch(() => null);
  }

  open(codec) {
    this.close();
    this.codec = codec;
    this.decoder = new VideoDecoder({
      output: (frame) => this.output(frame),
      error: (e) => this.fail(e),
    });
    this.decoder.configure({ codec, optimizeForLatency: true });
  }

  async output(frame) {
    const w = this.waiting.get(frame.timestamp);
    this.waiting.delete(frame.timestamp);
    try {
      const bitmap = await createImageBitmap(frame);
      if (w) {
        this.decodeMs = performance.now() - w.at;
        w.resolve(bitmap);
      } else {
        bitmap.close();
      }
    } catch (e) {
      w?.reject(e);
    } finally {
      frame.close();
    }
  }

  fail(e) {
    this.onError?.(`video decode: ${e.message ?? e}`);
    this.close();
    this.requestKey();
  }

  requestKey() {
    if (this.keyAsked) return;
    this.keyAsked = true;
    this.askKeyframe();
  }

  /** Drops the decoder (a new connection starts with a key frame). */
  close() {
    for (const w of this.waiting.values()) w.reject(new Error('decoder closed'));
    this.waiting.clear();
    if (this.decoder && this.decoder.state !== 'closed') this.decoder.close();
    this.decoder = null;
    this.codec = null;
  }
}
