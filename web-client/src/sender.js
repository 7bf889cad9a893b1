// What the client sends on its stream, and when. Changes only mark what changed; the pump sends
// each kind at most INPUT_HZ times a second, coalesced (the server merges too: latest wins), and
// a new session's body carries all of it at once. A camera that jumps (a reset, anything that
// teleports the view) goes as a `cut` message, so the server's temporal accumulation starts its
// history afresh instead of blending the old view into the new; ordinary moves go as `camera`.
// Owns the dirty marks and what the session was last sent; the client state, the camera, the
// adaptive rule, the quality log and the connection come in explicitly. No DOM here.
import { qualityRequest, heldKey } from './quality.js';

export const INPUT_HZ = 30;       // camera/light/quality messages per second at most
export const RESIZE_MIN_MS = 150; // resize messages at most this often
export const REFINE_MS = 250;     // rest before the server refines the view (the stream's refine_ms)
// The page's first session starts at FIRST_SCALE of the size: a small first frame shows soon, and
// the pump asks for the full size as soon as it is there.
export const FIRST_SCALE = 0.25;

export class InputSender {
  /**
   * conn (send, sendRaw, state), state (clientState.js), camera (OrbitCamera), adaptive
   * (AdaptiveQuality), qlog (QualityModeLog), wantedSize(scale) and subscribed() (the view's),
   * lowFirst: the first session starts at FIRST_SCALE.
   */
  constructor({ conn, state, camera, adaptive, qlog, wantedSize, subscribed, lowFirst = true }) {
    Object.assign(this, { conn, state, camera, adaptive, qlog, wantedSize, subscribed });
    this.dirty = { cut: false, camera: false, light: false, quality: false, stages: false, chroma: false, format: false };
    this.sent = { width: 0, height: 0, qkey: '', sizeAt: 0 };
    this.lastInputSend = 0;  // when the pump last sent input
    this.firstSession = lowFirst;
  }

  /** The camera moved (a drag, the wheel, a key step): an input, sent as `camera`. */
  cameraMoved(now) {
    this.dirty.camera = true;
    this.adaptive.input(now);
  }

  /** The camera jumped (reset to the scene's view): sent as `cut`, with the new camera. */
  cameraJumped(now) {
    this.dirty.cut = true;
    this.adaptive.input(now);
  }

  /** Light sliders and the gizmo are drags too: adaptive quality treats them like camera input. */
  lightMoved(now) {
    this.dirty.light = true;
    this.adaptive.input(now);
  }

  /** Marks `kind` ('light', 'quality', 'stages', 'chroma', 'format') to be sent. */
  mark(kind) {
    this.dirty[kind] = true;
  }

  /** Whether a change waits to be sent. */
  pending() {
    return Object.values(this.dirty).some(Boolean);
  }

  lightBody() {
    const d = this.state.desc;
    return { light: d.light, point_lights: d.point_lights, exposure: d.exposure, sky: d.sky };
  }

  /** What the server's stream settings should be (the stream message and a new session's body). */
  streamSettings() {
    return { fps: this.state.streamFps, refine_ms: this.state.refine ? REFINE_MS : 0 };
  }

  /** Sends the stream settings now (they are not rate-bounded: a control changed them). */
  sendStreamSettings() {
    this.conn.sendRaw({ type: 'stream', ...this.streamSettings() });
  }

  /** The body of POST /api/v1/sessions: everything the client holds (before the first hello: ?patch=). */
  makeSession(now, urlPatch) {
    const { state } = this;
    const t = this.adaptive.target(now);
    const scale = this.firstSession ? FIRST_SCALE : t.scale;
    this.firstSession = false;
    const d = state.desc ? { ...this.lightBody(), quality: state.desc.quality, camera: this.camera.toDesc() } : { ...urlPatch };
    const q = qualityRequest(t, { autoStill: state.autoStill, knobs: d.quality ?? {} });
    if (q.mode === 'knobs' && !d.quality) delete q.body.quality; // no knobs yet: the server's defaults
    const desc = { ...d, stages: this.subscribed(), ...q.body, ...this.wantedSize(scale), jpeg_chroma: state.chroma,
      format: state.video ? 'h264' : 'jpeg' };
    Object.keys(this.dirty).forEach((k) => { this.dirty[k] = false; }); // all of it is in the new desc
    return { desc, ...this.streamSettings() };
  }

  /**
   * A session's hello: it was created (or last updated) with this client's state, so nothing
   * needs re-sending: remember what it holds (`d`, its desc); the pump sends whatever changed
   * while away. A session joined again gets the stream settings.
   */
  helloReceived(d, created, now) {
    Object.assign(this.sent, { width: d.width ?? 0, height: d.height ?? 0, qkey: heldKey(d), sizeAt: now });
    this.qlog.reset(d.quality === 'auto' ? 'auto' : d.quality ? 'knobs' : null);
    if (!created) this.sendStreamSettings();
  }

  /**
   * Sends what changed, at most INPUT_HZ times a second. Returns the adaptive target and the
   * quality mode it asked for ({t, mode}), or null when nothing could be sent (not live, no desc
   * yet, too soon).
   */
  pump(now) {
    const { conn, state, dirty, sent } = this;
    if (conn.state !== 'live' || !state.desc) return null;
    if (now - this.lastInputSend < 1000 / INPUT_HZ) return null;
    const t = this.adaptive.target(now);
    let any = false;
    const send = (type, body) => { any = true; return conn.send(type, body); };
    if (dirty.cut) send('cut', { camera: this.camera.toDesc() });
    else if (dirty.camera) send('camera', { camera: this.camera.toDesc() });
    dirty.cut = dirty.camera = false;
    if (dirty.light) { send('light', this.lightBody()); dirty.light = false; }
    const q = qualityRequest(t, { autoStill: state.autoStill, knobs: state.desc.quality });
    if (dirty.quality || q.key !== sent.qkey) {
      this.qlog.sent(send('quality', q.body), q.mode);
      sent.qkey = q.key;
      dirty.quality = false;
    }
    if (dirty.stages) { send('stages', { stages: this.subscribed() }); dirty.stages = false; }
    if (dirty.chroma) { send('quality', { jpeg_chroma: state.chroma }); dirty.chroma = false; }
    if (dirty.format) { send('patch', { format: state.video ? 'h264' : 'jpeg' }); dirty.format = false; }
    const size = this.wantedSize(t.scale);
    if ((size.width !== sent.width || size.height !== sent.height) && now - sent.sizeAt >= RESIZE_MIN_MS) {
      send('resize', size);
      Object.assign(sent, size, { sizeAt: now });
    }
    if (any) this.lastInputSend = now;
    return { t, mode: q.mode };
  }
}
