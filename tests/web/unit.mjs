// Unit tests of the web client's pure modules (no browser): frame header parsing, frame assembly,
// /metrics parsing, the orbit camera, the adaptive-quality rule and quality=auto for still frames,
// the client state from the URL and what the input sender puts on the stream.   node tests/web/unit.mjs
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { parseFrame, FrameAssembler, parsePassMetrics } from '../../web-client/src/protocol.js';
import { OrbitCamera } from '../../web-client/src/camera.js';
import { tickLabels, decimalsFor } from '../../web-client/src/chartfmt.js';
import { AdaptiveQuality } from '../../web-client/src/adaptive.js';
import { stageNamesFrom, subscribedStages } from '../../web-client/src/stages.js';
import { gridColumns, imageCssSize, cappedDpr, dprCapAfter, wantedSize } from '../../web-client/src/sizing.js';
import { saveRequest } from '../../web-client/src/save.js';
import { CameraGestures, ORBIT_PER_PX } from '../../web-client/src/input.js';
import { FramePresenter } from '../../web-client/src/frames.js';
import { sunAngles, sunDirection, rgbToHex, hexToRgb } from '../../web-client/src/sun.js';
import { qualityRequest, heldKey, isAutoError, QualityModeLog, qualityDefaults, knobBounds } from '../../web-client/src/quality.js';
import { createClientState, controlsFromHello, DEFAULT_GRID } from '../../web-client/src/clientState.js';
import { InputSender, INPUT_HZ, FIRST_SCALE } from '../../web-client/src/sender.js';
import { RateMeter } from '../../web-client/src/ratemeter.js';
import { StageView } from '../../web-client/src/view.js';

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
/** A header of `version` with `marks` (µs each) at 72 and the previous write after them. */
function pathFrame(version, marks, prevWriteUs, payload = [9, 8]) {
  const size = 72 + 4 * marks.length + 4;
  const buf = new ArrayBuffer(size + payload.length);
  new Uint8Array(buf).set(new Uint8Array(frame({ payload: [] })).subarray(0, 64));
  const v = new DataView(buf);
  v.setUint16(4, version, true); v.setUint16(6, size, true); v.setUint32(52, payload.length, true);
  marks.forEach((us, i) => v.setUint32(72 + 4 * i, us, true));
  v.setUint32(size - 4, prevWriteUs, true);
  new Uint8Array(buf, size).set(payload);
  return buf;
}
const laterMarks = { applied: 20, submitted: 40, gpuDone: 4000, encoded: 4100, queued: 4150, writeStart: 4160 };

test('a version 4 header gives the input path and the previous write', () => {
  const f = parseFrame(pathFrame(4, [15, ...Object.values(laterMarks)], 900));
  assert.deepEqual(f.inputPathUs, { read: 15, ...laterMarks });
  assert.equal(f.prevWriteUs, 900); assert.deepEqual([...f.payload], [9, 8]);
});
test('a version 3 header gives the input path and the previous write', () => {
  const f = parseFrame(pathFrame(3, Object.values(laterMarks), 900));
  assert.deepEqual(f.inputPathUs, { read: 0, ...laterMarks }, 'timed from the read');
  assert.equal(f.prevWriteUs, 900); assert.deepEqual([...f.payload], [9, 8]);
  assert.equal(parseFrame(pathFrame(3, Array(6).fill(0xffffffff), 0)).inputPathUs, null,
    'a frame that answers no socket input');
  assert.equal(parseFrame(pathFrame(4, Array(7).fill(0xffffffff), 0)).inputPathUs, null);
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

test('the stage list is the server\'s, in index order, and the grid keeps to it', () => {
  const names = stageNamesFrom({ stages: [{ index: 1, name: 'normals' }, { index: 0, name: 'depth' }] });
  assert.deepEqual(names, ['depth', 'normals']);
  assert.deepEqual(stageNamesFrom(null), []);
  const view = { grid: true, stage: 'final', gridStages: ['depth', 'ssao'], stageNames: names };
  assert.deepEqual(subscribedStages(view), ['depth']);
  assert.deepEqual(subscribedStages({ ...view, stageNames: [] }), ['depth', 'ssao']);
  assert.deepEqual(subscribedStages({ ...view, grid: false }), ['final']);
});

test('the size asked for: view x capped DPR x scales, even sides, the longest side over supersample', () => {
  assert.equal(cappedDpr(3, 2), 2);
  assert.equal(cappedDpr(undefined, 2), 1);
  const base = { css: { w: 800, h: 450 }, dpr: 2, resScale: 1, adaptiveScale: 0.5, maxSide: 4096 };
  assert.deepEqual(wantedSize(base), { width: 800, height: 450 });
  // supersample 2 halves what may be asked for: 1000 / 2 = 500 on the longer side.
  assert.deepEqual(wantedSize({ ...base, adaptiveScale: 1, maxSide: 1000, supersample: 2 }), { width: 500, height: 282 });
  assert.deepEqual(wantedSize({ ...base, css: { w: 3, h: 5 } }), { width: 16, height: 16 });
  assert.equal(gridColumns(8, 1600, 900), 3);
  assert.equal(gridColumns(1, 100, 100), 1);
  assert.deepEqual(imageCssSize({ width: 100, height: 60 }, false, 4, 2), { w: 100, h: 60 });
  assert.deepEqual(imageCssSize({ width: 112, height: 64 }, true, 4, 2), { w: 50, h: 26 });
  // A still frame of 4000 ms at DPR 2 against a 1000 ms budget: half the ratio (a quarter the pixels).
  assert.equal(dprCapAfter({ gpuMs: 3000, renderMs: 100, encodeMs: 1000 }, 2, 1000), 1);
  assert.equal(dprCapAfter({ gpuMs: 10, renderMs: 10, encodeMs: 10 }, 2, 1000), null);
});

test('the sun gizmo round-trips a direction through azimuth and elevation', () => {
  const d = sunDirection(30, 45);
  const { az, el } = sunAngles(d);
  assert.ok(Math.abs(az - 30) < 0.01 && Math.abs(el - 45) < 0.01, `${az} ${el}`);
  assert.equal(sunDirection(0, 200)[1], -1); // elevation clamped to 90: straight down
  assert.equal(rgbToHex([1, 0.5, 0]), '#ff8000');
  assert.deepEqual(hexToRgb('#ff8000'), [1, 0.502, 0]);
});

test('a saved stage asks for that one stage at the given size, from the session\'s desc', () => {
  const desc = { stage: 'depth', stages: ['final', 'ssao'], exposure: 1.5, width: 64, height: 36 };
  assert.deepEqual(saveRequest(desc, 'ssao', 'exr', { width: 1280, height: 720 }),
    { stages: ['ssao'], exposure: 1.5, format: 'exr', width: 1280, height: 720 });
  assert.equal(desc.stage, 'depth'); // the session's desc is not changed
});

test('camera gestures: a drag orbits, a right drag pans, two pointers pinch-zoom, keys step', () => {
  const calls = [];
  const camera = { orbit: (a, b) => calls.push(['orbit', a, b]), pan: (a, b) => calls.push(['pan', a, b]),
    zoom: (f) => calls.push(['zoom', f]) };
  const adaptive = { held: false, input: () => {} };
  let changes = 0;
  const g = new CameraGestures({ camera, adaptive, onChange: () => { changes++; } });
  assert.equal(g.down({ id: 1, x: 0, y: 0, button: 3 }, 0), false); // back/forward buttons are not ours
  g.down({ id: 1, x: 0, y: 0, button: 0 }, 0);
  assert.equal(adaptive.held, true);
  g.move({ id: 1, x: 10, y: 5 }, 100);
  assert.deepEqual(calls.pop(), ['orbit', -10 * ORBIT_PER_PX, 5 * ORBIT_PER_PX]);
  g.up(1, 1);
  assert.equal(adaptive.held, false);
  g.down({ id: 2, x: 0, y: 0, button: 2 }, 2);
  g.move({ id: 2, x: 50, y: 0 }, 100);
  assert.deepEqual(calls.pop(), ['pan', 0.5, 0]);
  g.up(2, 3);
  // Two fingers 100 px apart move to 200 px: the view zooms in by half.
  g.down({ id: 3, x: 0, y: 0, button: 0 }, 4);
  g.down({ id: 4, x: 100, y: 0, button: 0 }, 4);
  g.move({ id: 4, x: 100, y: 0 }, 100); // sets the pinch
  calls.length = 0;
  g.move({ id: 4, x: 200, y: 0 }, 100);
  assert.deepEqual(calls[0], ['zoom', 0.5]);
  assert.equal(g.key('Enter', false), false);
  assert.equal(g.key('ArrowUp', true), true);
  assert.deepEqual(calls.pop(), ['pan', 0, -0.05]);
  assert.ok(changes >= 5);
});

test('frame presentation: latest wins while decoding, stale and older frames are not drawn, bitmaps closed', async () => {
  const closed = [];
  const bitmap = (id) => ({ id, close: () => closed.push(id) });
  const group = (frameId, inputSeq = frameId) => ({ frameId, stages: new Map([[0, { frameId, inputSeq }]]) });
  let release;
  const gate = new Promise((r) => { release = r; });
  const drawnIds = [];
  let onScreen = -1;
  const p = new FramePresenter({
    decode: async (f) => { if (f.frameId === 1) await gate; return bitmap(f.frameId); },
    isStale: (g) => g.frameId === 99,
    isNewer: (g) => g.frameId > onScreen,
    draw: (g) => { drawnIds.push(g.frameId); onScreen = g.frameId; },
    onError: () => assert.fail('no decode fails here'),
  });
  p.push(group(1)); // decoding, held at the gate
  p.push(group(2)); // waits
  p.push(group(3)); // replaces 2: latest wins
  p.push(group(99)); // stale: dropped before decoding
  release();
  while (p.decoding) await new Promise((r) => setTimeout(r, 1));
  assert.deepEqual(drawnIds, [1, 3]);
  assert.deepEqual(closed, [1]); // frame 1's bitmap closed when 3 replaced it on screen
  assert.equal(p.shown.group.frameId, 3);
  onScreen = 10;
  p.push(group(4)); // older than the screen: decoded, not drawn, closed
  while (p.decoding) await new Promise((r) => setTimeout(r, 1));
  assert.deepEqual(drawnIds, [1, 3]);
  assert.deepEqual(closed, [1, 4]);
});

test('the client state comes from the URL: defaults, numbers, and ?patch= knobs turning auto off', () => {
  const { state: d, urlPatch: none } = createClientState(new URLSearchParams(''));
  assert.deepEqual(none, {});
  assert.equal(d.stage, 'final'); assert.equal(d.grid, false); assert.deepEqual(d.gridStages, DEFAULT_GRID);
  assert.equal(d.autoStill, true); assert.equal(d.chroma, '420'); assert.equal(d.maxSide, 4096); assert.equal(d.desc, null);
  const q = new URLSearchParams({ max: '320', scale: 'x', grid: '1', gridstages: 'depth,ssao',
    patch: JSON.stringify({ quality: { ssao_samples: 8 }, jpeg_chroma: 444 }) });
  const { state: s, urlPatch } = createClientState(q);
  assert.equal(s.maxSide, 320); assert.equal(s.resScale, 1); // not a number: the default
  assert.equal(s.grid, true); assert.deepEqual(s.gridStages, ['depth', 'ssao']);
  assert.equal(s.autoStill, false); assert.equal(s.chroma, '444'); assert.equal(urlPatch.quality.ssao_samples, 8);
  q.set('auto', '1');
  assert.equal(createClientState(q).state.autoStill, true);
  // A ?patch= that is not a JSON object is ignored, not a crash later.
  for (const bad of ['{', 'null', '[1]', '7']) assert.deepEqual(createClientState(new URLSearchParams({ patch: bad })).urlPatch, {});
});

test('the controls start from the hello desc with ?patch= over it and the schema defaults for missing knobs', () => {
  const d = { light: { direction: [0, -1, 0], color: [1, 1, 1], intensity: 2 }, exposure: 1.5, jpeg_quality: 70, jpeg_chroma: '444' };
  const c = controlsFromHello(d, { light: { intensity: 5 }, sky: 'sunset' }, { ssao_samples: 16 });
  assert.deepEqual(c.desc.light, { direction: [0, -1, 0], color: [1, 1, 1], intensity: 5 });
  assert.equal(c.desc.exposure, 1.5); assert.equal(c.desc.sky, 'sunset');
  assert.deepEqual(c.desc.quality, { ssao_samples: 16 });
  assert.equal(c.desc.point_lights.count, 12); // the client's default when the server sent none
  assert.equal(c.userJpeg, 70); assert.equal(c.chroma, '444');
});

/** An InputSender on a fake live connection that records every message; `t` steps the clock. */
function senderRig() {
  const sent = [];
  const raw = [];
  const conn = { state: 'live', send: (type, body) => { sent.push({ type, ...body }); return sent.length; }, sendRaw: (o) => raw.push(o) };
  const { state } = createClientState(new URLSearchParams('refine=0'));
  state.desc = { light: { intensity: 3 }, point_lights: { count: 1 }, exposure: 1, sky: 'default', quality: { ssao_samples: 8 } };
  state.autoStill = false;
  const camera = new OrbitCamera();
  const adaptive = new AdaptiveQuality({ targetFps: 20 });
  adaptive.enabled = false; // the size and JPEG quality stay put: only the marks decide
  const sender = new InputSender({ conn, state, camera, adaptive, qlog: new QualityModeLog(),
    wantedSize: () => ({ width: 320, height: 180 }), subscribed: () => ['final'] });
  sender.helloReceived({ width: 320, height: 180, quality: state.desc.quality, jpeg_quality: 85 }, true, 0);
  let now = 1000;
  const step = (ms = 1000 / INPUT_HZ + 5) => { now += ms; sender.pump(now); };
  return { sent, raw, conn, state, camera, sender, step, now: () => now };
}

test('input: a drag is sent as camera messages, a reset of the view as one cut with the camera', () => {
  const { sent, camera, sender, step, now } = senderRig();
  step();
  assert.deepEqual(sent, [], 'a session that holds everything is sent nothing');
  for (let i = 0; i < 5; i++) { camera.orbit(0.05, 0); sender.cameraMoved(now()); step(); }
  assert.deepEqual(sent.map((m) => m.type), ['camera', 'camera', 'camera', 'camera', 'camera']);
  assert.deepEqual(sent.at(-1).camera, camera.toDesc());
  sent.length = 0;
  camera.reset();
  sender.cameraJumped(now());
  step();
  assert.deepEqual(sent.map((m) => m.type), ['cut']);
  assert.deepEqual(sent[0].camera, camera.toDesc());
  // A move marked in the same period as the jump goes with the cut, not as a camera of its own.
  sent.length = 0;
  camera.orbit(0.1, 0); sender.cameraMoved(now());
  camera.reset(); sender.cameraJumped(now());
  step();
  assert.deepEqual(sent.map((m) => m.type), ['cut']);
  step();
  assert.deepEqual(sent.map((m) => m.type), ['cut'], 'sent once');
});

test('input: at most INPUT_HZ sends a second, changes coalesced, nothing while not live', () => {
  const { sent, conn, state, camera, sender, step, now } = senderRig();
  camera.orbit(0.1, 0); sender.cameraMoved(now());
  step();
  camera.orbit(0.1, 0); sender.cameraMoved(now());
  step(5); // too soon: kept
  assert.equal(sent.length, 1);
  step();
  assert.equal(sent.length, 2);
  state.desc.exposure = 2; sender.lightMoved(now());
  sender.mark('stages');
  step();
  assert.deepEqual(sent.slice(2).map((m) => m.type), ['light', 'stages']);
  assert.equal(sent[2].exposure, 2);
  conn.state = 'disconnected';
  sender.cameraJumped(now());
  step();
  assert.equal(sent.length, 4);
  assert.ok(sender.pending(), 'the cut waits for the connection');
});

test('input: a new session carries every change (small at first) and a joined one gets the stream settings', () => {
  const { sent, raw, state, camera, sender } = senderRig();
  camera.orbit(0.2, 0); sender.cameraJumped(0); sender.mark('quality');
  const body = sender.makeSession(0, {});
  assert.equal(sender.pending(), false, 'nothing left to send: all of it is in the body');
  assert.deepEqual(body.desc.camera, camera.toDesc());
  assert.deepEqual(body.desc.quality, state.desc.quality);
  assert.deepEqual(body.desc.stages, ['final']);
  assert.equal(body.refine_ms, 0);
  assert.ok(FIRST_SCALE < 1);
  sender.helloReceived({ width: 80, height: 46 }, false, 0);
  assert.deepEqual(raw, [{ type: 'stream', fps: 0, refine_ms: 0 }]);
  assert.equal(sent.length, 0);
});

test('the video rate counts the bytes of the last second', () => {
  const m = new RateMeter();
  m.add(0, 125000); m.add(500, 125000);
  assert.equal(m.mbps(900), 2);
  assert.equal(m.mbps(1200), 1); // the first sample left the window
  assert.equal(m.mbps(5000), 0);
});

test('the view draws the picked stage, records what is on screen, and knows a refinement', () => {
  const calls = [];
  const fakeCanvas = (w, h) => ({ width: w, height: h, dataset: {}, getBoundingClientRect: () => ({ width: w, height: h }),
    getContext: () => ({ fillRect: () => {}, drawImage: (bmp, x, y, dw, dh) => calls.push({ bmp: bmp.name, x, y, dw, dh }) }) });
  const { state } = createClientState(new URLSearchParams(''));
  state.stageNames = ['depth', 'final'];
  const label = { textContent: '' };
  const view = new StageView({ state, canvas: fakeCanvas(400, 200), grid: {}, area: fakeCanvas(400, 200), label,
    lastShown: () => null, dpr: () => 1 });
  const group = (frameId, inputSeq) => {
    const stages = new Map([[0, { stageIndex: 0, inputSeq, width: 200, height: 200, sentAt: 10 }],
      [1, { stageIndex: 1, inputSeq, width: 200, height: 200, sentAt: 10 }]]);
    return { frameId, stages, bitmaps: [...stages.values()].map((f) => [f, { name: `s${f.stageIndex}#${frameId}`, width: 200, height: 200 }]) };
  };
  const g1 = group(5, 3);
  const r1 = view.show(g1, g1.bitmaps, 60, () => 'knobs');
  // Only the picked stage ('final'), letterboxed: a square image centred in a 400x200 view.
  assert.deepEqual(calls, [{ bmp: 's1#5', x: 100, y: 0, dw: 200, dh: 200 }]);
  assert.equal(view.canvas.dataset.stage, 'final');
  assert.equal(r1.latency, 50); assert.equal(r1.refined, false);
  assert.deepEqual({ ...view.drawn, firstSize: undefined }, { frameId: 5, inputSeq: 3, count: 1, stages: ['depth', 'final'],
    width: 200, height: 200, latency: 50, mode: 'single', qualityMode: 'knobs', refined: false, firstSize: undefined });
  const g2 = group(6, 3); // the same input again: the server's still refinement
  assert.equal(view.show(g2, g2.bitmaps, 70, () => 'knobs').refined, true);
  state.refine = false;
  const g3 = group(7, 3);
  assert.equal(view.show(g3, g3.bitmaps, 80, () => 'knobs').refined, false, 'no refinement asked for');
  assert.match(label.textContent, /final · 200×200 · #7/);
});
