// Unit tests of the web client's pure modules (no browser): frame header parsing, frame assembly,
// /metrics parsing, the orbit camera, the adaptive-quality rule and quality=auto for still frames.   node tests/web/unit.mjs
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { parseFrame, FrameAssembler, parsePassMetrics } from '../../web-client/src/protocol.js';
import { OrbitCamera } from '../../web-client/src/camera.js';
import { tickLabels, decimalsFor } from '../../web-client/src/chartfmt.js';
import { AdaptiveQuality } from '../../web-client/src/adaptive.js';
import { qualityRequest, heldKey, isAutoError, QualityModeLog, qualityDefaults, knobBounds } from '../../web-client/src/quality.js';

function frame({ id = 7, seq = 3, stage = 9, count = 1, w = 320, h = 180, payload = [1, 2, 3] } = {}) {
  const buf = new ArrayBuffer(64 + payload.length);
  const v = new DataView(buf);
  [..."BODH"].forEach((c, i) => v.setUint8(i, c.charCodeAt(0)));
  v.setUint16(4, 1, true); v.setUint16(6, 64, true);
  v.setBigUint64(8, BigInt(id), true); v.setBigUint64(16, BigInt(seq), true);
  v.setUint8(24, stage); v.setUint8(25, 0); v.setUint16(26, count, true);
  v.setUint32(28, w, true); v.setUint32(32, h, true);
  v.setFloat32(36, 12.5, true); v.setFloat32(48, 20, true);
  v.setUint32(52, payload.length, true);
  new Uint8Array(buf, 64).set(payload);
  return buf;
}

test('header fields decode little-endian', () => {
  const f = parseFrame(frame());
  assert.equal(f.frameId, 7); assert.equal(f.inputSeq, 3); assert.equal(f.stageIndex, 9);
  assert.equal(f.width, 320); assert.equal(f.height, 180); assert.equal(f.gpuMs, 12.5);
  assert.equal(f.mime, 'image/jpeg'); assert.deepEqual([...f.payload], [1, 2, 3]);
});
test('a version 3 header gives the input path and the previous write', () => {
  const payload = [9, 8];
  const buf = new ArrayBuffer(100 + payload.length);
  new Uint8Array(buf).set(new Uint8Array(frame({ payload: [] })).subarray(0, 64));
  const v = new DataView(buf);
  v.setUint16(4, 3, true); v.setUint16(6, 100, true); v.setUint32(52, payload.length, true);
  [20, 40, 4000, 4100, 4150, 4160].forEach((us, i) => v.setUint32(72 + 4 * i, us, true));
  v.setUint32(96, 900, true);
  new Uint8Array(buf, 100).set(payload);
  const f = parseFrame(buf);
  assert.deepEqual(f.inputPathUs, { applied: 20, submitted: 40, gpuDone: 4000, encoded: 4100,
    queued: 4150, writeStart: 4160 });
  assert.equal(f.prevWriteUs, 900); assert.deepEqual([...f.payload], payload);
  for (let i = 0; i < 6; ++i) v.setUint32(72 + 4 * i, 0xffffffff, true);
  assert.equal(parseFrame(buf).inputPathUs, null, 'a frame that answers no socket input');
  assert.equal(parseFrame(frame()).inputPathUs, null, 'version 1: no path');
});
test('bad magic and short frames are refused', () => {
  const b = frame(); new DataView(b).setUint8(0, 0x58);
  assert.throws(() => parseFrame(b), /magic/);
  assert.throws(() => parseFrame(new ArrayBuffer(10)), /short/);
});
test('assembler emits a frame when all its stages arrived, drops stale ones', () => {
  const out = [];
  const a = new FrameAssembler((g) => out.push(g));
  a.push(parseFrame(frame({ id: 1, stage: 0, count: 2 })));
  a.push(parseFrame(frame({ id: 2, stage: 0, count: 2 }))); // 1 abandoned
  a.push(parseFrame(frame({ id: 1, stage: 9, count: 2 }))); // stale
  a.push(parseFrame(frame({ id: 2, stage: 9, count: 2 })));
  assert.equal(out.length, 1); assert.equal(out[0].frameId, 2); assert.equal(out[0].stages.size, 2);
  assert.equal(a.abandoned, 1);
});
test('pass metrics parse', () => {
  const m = parsePassMetrics('bodhi_pass_gpu_seconds_bucket{pass="ssao",le="0.05"} 2\nbodhi_pass_gpu_seconds_sum{pass="ssao"} 0.0275\nbodhi_pass_gpu_seconds_count{pass="ssao"} 2\nbodhi_frame_gpu_seconds_sum 9\n');
  assert.deepEqual(m, { ssao: { sum: 27.5, count: 2 } }, 'sums in milliseconds');
});
test('camera reset reproduces the home eye; orbit keeps the distance', () => {
  const c = new OrbitCamera({ eye: [2.2, 1.3, 2.6], target: [0, 0.45, 0], fov_deg: 40 });
  c.toDesc().eye.forEach((x, i) => assert.ok(Math.abs(x - [2.2, 1.3, 2.6][i]) < 1e-4));
  const d0 = c.distance;
  c.orbit(0.5, 0.2); c.orbit(0, 10); // pitch clamps below the pole
  assert.ok(Math.abs(Math.hypot(...c.eye().map((x, i) => x - c.target[i])) - d0) < 1e-9);
  assert.ok(c.pitch < Math.PI / 2);
  c.reset(); assert.ok(Math.abs(c.toDesc().eye[0] - 2.2) < 1e-4);
});
test('adaptive: slow drag lowers the scale, still returns to full quality', () => {
  const a = new AdaptiveQuality({ targetFps: 20 });
  a.userJpeg = 90;
  let t = 0;
  a.held = true;
  for (let i = 0; i < 20; i++) { t += 200; a.input(t); a.frame(t, 400, 150); }
  const drag = a.target(t);
  assert.ok(drag.scale < 0.6, `scale ${drag.scale}`); assert.ok(drag.scale >= 0.25);
  assert.ok(drag.jpeg <= 65); assert.equal(drag.still, false);
  a.held = false;
  const still = a.target(t + 1000);
  assert.deepEqual(still, { scale: 1, jpeg: 90, still: true });
});
test('adaptive: fast frames grow the scale back, network-bound drags lower JPEG more', () => {
  const a = new AdaptiveQuality({ targetFps: 10 });
  a.dragScale = 0.5; a.held = true;
  let t = 0;
  for (let i = 0; i < 30; i++) { t += 40; a.input(t); a.frame(t, 30, 10); }
  assert.ok(a.target(t).scale > 0.5);
  const b = new AdaptiveQuality({ targetFps: 20 });
  b.held = true; t = 0;
  for (let i = 0; i < 10; i++) { t += 300; b.input(t); b.frame(t, 300, 20); }
  assert.equal(b.target(t).jpeg, 40);
});
test('quality=auto: still asks for auto, drags and auto-off send the knobs', () => {
  const a = new AdaptiveQuality({ targetFps: 20 });
  a.userJpeg = 90;
  const knobs = { shadow_map_size: 512, ssao_samples: 8 };
  let t = 0;
  a.held = true;
  for (let i = 0; i < 20; i++) { t += 200; a.input(t); a.frame(t, 400, 150); }
  const drag = a.target(t);
  a.held = false;
  const still = a.target(t + 1000);
  assert.equal(drag.still, false); assert.equal(still.still, true);
  // Dragging: explicit knobs and the adaptive (capped) JPEG quality, with auto on or off.
  for (const autoStill of [true, false]) {
    const q = qualityRequest(drag, { autoStill, knobs });
    assert.equal(q.mode, 'knobs');
    assert.deepEqual(q.body, { quality: knobs, jpeg_quality: drag.jpeg });
    assert.ok(drag.jpeg <= 65);
  }
  // Still with auto on: the string "auto" and no jpeg_quality (the server picks both).
  const sa = qualityRequest(still, { autoStill: true, knobs });
  assert.deepEqual(sa, { mode: 'auto', key: 'auto', body: { quality: 'auto' } });
  // Still with auto off (a knob edited by hand): the user's knobs and JPEG quality.
  const so = qualityRequest(still, { autoStill: false, knobs });
  assert.deepEqual(so.body, { quality: knobs, jpeg_quality: 90 });
  // The key changes between drag, still and auto, so the pump re-sends on each switch.
  assert.equal(new Set([qualityRequest(drag, { autoStill: true, knobs }).key, sa.key, so.key]).size, 3);
  // Adaptive off means every frame is "still": auto on asks for auto throughout.
  a.enabled = false;
  assert.equal(qualityRequest(a.target(t), { autoStill: true, knobs }).mode, 'auto');
  // What a session holds (its hello desc) compares with the request's key.
  assert.equal(heldKey({ quality: 'auto', jpeg_quality: 85 }), sa.key);
  assert.equal(heldKey({ quality: knobs, jpeg_quality: 90 }), so.key);
  assert.ok(isAutoError({ code: 'auto_quality_unavailable' }));
  assert.ok(isAutoError({ code: 'invalid_field', field: 'quality' }));
  assert.ok(!isAutoError({ code: 'invalid_field', field: 'camera.fov_deg' }));
});
test('quality=auto: each frame reports the mode of the newest quality message it reflects', () => {
  const log = new QualityModeLog();
  log.reset('auto'); // session created with quality=auto
  log.sent(3, 'knobs'); // drag
  log.sent(9, 'auto'); // still again
  log.sent(0, 'knobs'); // not connected: nothing was sent
  assert.equal(log.modeAt(0), 'auto');
  assert.equal(log.modeAt(2), 'auto');
  assert.equal(log.modeAt(3), 'knobs');
  assert.equal(log.modeAt(8), 'knobs');
  assert.equal(log.modeAt(12), 'auto');
});

test('auth: a 401 is announced once per request, never retried; the token is kept for the tab', async () => {
  const mem = new Map();
  globalThis.sessionStorage = { getItem: (k) => mem.get(k) ?? null, setItem: (k, v) => mem.set(k, v), removeItem: (k) => mem.delete(k) };
  const { authFetch, authEvents, wsProtocols, token, setToken, takeTokenFromHash } = await import('../../web-client/src/auth.js');
  const seen = [];
  globalThis.fetch = async (url, opts) => {
    seen.push(opts.headers.Authorization ?? '');
    return { status: opts.headers.Authorization === 'Bearer good-token-0123456789' ? 200 : 401 };
  };
  const reasons = [];
  authEvents.addEventListener('needed', (e) => reasons.push(e.detail.reason));
  assert.deepEqual(wsProtocols(), ['bodhi']);
  // No token: one request, one 'required', the 401 handed back.
  assert.equal((await authFetch('/api/v1/info')).status, 401);
  assert.deepEqual(seen, ['']);
  assert.deepEqual(reasons, ['required']);
  // Given (by the form): sent at once as header and subprotocol.
  setToken('good-token-0123456789');
  assert.equal((await authFetch('/api/v1/info')).status, 200);
  assert.deepEqual(seen, ['', 'Bearer good-token-0123456789']);
  assert.deepEqual(wsProtocols(), ['bodhi', 'bodhi.bearer.good-token-0123456789']);
  assert.deepEqual(reasons, ['required']);
  // A refused token is forgotten and said to be refused, with one request only.
  setToken('stale-token-0123456789');
  assert.equal((await authFetch('/api/v1/info')).status, 401);
  assert.equal(seen.length, 3);
  assert.equal(token(), '');
  assert.deepEqual(reasons, ['required', 'refused']);
  // A #token= link: read into the store, removed from the address bar, other fragments kept.
  const replaced = [];
  const hist = { state: null, replaceState: (st, t, url) => replaced.push(url) };
  assert.equal(takeTokenFromHash({ hash: '#view=2&token=link-token-0123456789', pathname: '/', search: '?max=320' }, hist), true);
  assert.equal(token(), 'link-token-0123456789');
  assert.deepEqual(replaced, ['/?max=320#view=2']);
  assert.equal(takeTokenFromHash({ hash: '#other', pathname: '/', search: '' }, hist), false);
  assert.equal(replaced.length, 1);
});
test('chart ticks never repeat a label: decimals follow the tick step', () => {
  assert.deepEqual(tickLabels([0, 0.5, 1, 1.5, 2], 0.5, 's'), ['0.0s', '0.5s', '1.0s', '1.5s', '2.0s']);
  assert.deepEqual(tickLabels([10, 20, 30], 10), ['10', '20', '30']);
  assert.deepEqual(tickLabels([0.05, 0.1, 0.15], 0.05), ['0.05', '0.10', '0.15']);
  assert.deepEqual(tickLabels([1000, 1500, 2000], 500), ['1.0k', '1.5k', '2.0k']);
  for (const incr of [0.001, 0.02, 0.25, 0.5, 2, 50, 250]) {
    const splits = [0, 1, 2, 3, 4].map((i) => 1 + i * incr);
    const labels = tickLabels(splits, incr);
    assert.equal(new Set(labels).size, labels.length, `incr ${incr}: ${labels}`);
  }
  assert.equal(decimalsFor(1), 0);
});

test('quality defaults and slider bounds come from the server schema, not a copy', () => {
  const schema = { quality: [
    { name: 'shadow_map_size', type: 'integer', default: 4096, range: { min: 64, max: 8192, min_open: false, max_open: false } },
    { name: 'ssao_radius', type: 'number', default: 0.35, range: { min: 0, max: 10, min_open: true, max_open: false } },
    { name: 'edge_blur', type: 'boolean', default: true },
  ] };
  assert.deepEqual(qualityDefaults(schema), { shadow_map_size: 4096, ssao_radius: 0.35, edge_blur: true });
  assert.deepEqual(qualityDefaults(null), {});
  const b = knobBounds(schema, { ssao_radius: 0.01 });
  assert.deepEqual(b.shadow_map_size, { min: 64, max: 8192 });
  assert.equal(b.ssao_radius.min, 0.01, 'an open lower bound starts one step above it');
  assert.equal(b.edge_blur, undefined);
});
