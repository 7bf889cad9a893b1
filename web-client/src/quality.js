// quality=auto for still frames: which quality the client asks for, and which one a frame used.
// Pure logic (no DOM) so the rule is easy to read and to test; README.md documents it.

/** The server's default knobs from GET /api/v1/schema (core/Knobs.h defines them; the
 * client keeps no copy): what the controls show while a session is on "auto" (its desc then says
 * only "auto", not the knobs the server applies). {} without a schema. */
export function qualityDefaults(schema) {
  const out = {};
  for (const k of schema?.quality ?? []) out[k.name] = k.default;
  return out;
}

/** The slider bounds of each numeric knob from the schema: {name: {min, max}}; an open lower
 * bound (e.g. ssao_radius > 0) starts one step above it. */
export function knobBounds(schema, steps = {}) {
  const out = {};
  for (const k of schema?.quality ?? []) {
    if (!k.range) continue;
    const step = steps[k.name] ?? (k.type === 'integer' ? 1 : 0.01);
    out[k.name] = { min: k.range.min_open ? k.range.min + step : k.range.min, max: k.range.max };
  }
  return out;
}

/**
 * The quality part of the desc/message for the adaptive target t ({still, jpeg}):
 * still frames ask for "auto" when autoStill is on (the server picks the knobs and JPEG quality);
 * drags, and every frame with auto off, send the explicit knobs and the adaptive JPEG quality.
 * key changes exactly when the message must be re-sent.
 */
export function qualityRequest(t, { autoStill, knobs }) {
  if (autoStill && t.still) return { mode: 'auto', key: 'auto', body: { quality: 'auto' } };
  return { mode: 'knobs', key: `knobs:${t.jpeg}`, body: { quality: knobs, jpeg_quality: t.jpeg } };
}

/** The key of what a session already holds (from its hello desc), to compare with qualityRequest's. */
export function heldKey(desc) {
  if (!desc || desc.quality == null) return '';
  return desc.quality === 'auto' ? 'auto' : `knobs:${desc.jpeg_quality}`;
}

/** True when a server error (REST or WebSocket) says quality=auto cannot be had. */
export function isAutoError(err) {
  return !!err && (err.code === 'auto_quality_unavailable' || (err.code === 'invalid_field' && err.field === 'quality'));
}

/** Which quality mode each sent seq asked for, so a frame (which echoes the newest seq it
 * reflects) can say which mode it was rendered with. */
export class QualityModeLog {
  constructor() { this.reset(null); }
  /** A new or rejoined session holds mode before any message of ours. */
  reset(mode) { this.entries = [{ seq: 0, mode }]; }
  sent(seq, mode) {
    if (!seq) return;
    this.entries.push({ seq, mode });
    if (this.entries.length > 64) this.entries.splice(1, this.entries.length - 64);
  }
  /** The mode of the newest quality message at or before seq. */
  modeAt(seq) {
    let m = this.entries[0].mode;
    for (const e of this.entries) if (e.seq <= seq) m = e.mode; else break;
    return m;
  }
}
