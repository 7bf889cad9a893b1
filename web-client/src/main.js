// Bodhi web client: wires the stream, the camera, the controls, the stage grid and the stats.
import './app.css';
import { Connection } from './connection.js';
import { FrameAssembler } from './protocol.js';
import { VideoStream, videoSupported } from './video.js';
import { OrbitCamera } from './camera.js';
import { AdaptiveQuality } from './adaptive.js';
import { Stats } from './stats.js';
import { authFetch, authEvents, setToken, takeTokenFromHash } from './auth.js';
import { stageNamesFrom } from './stages.js';
import { createToast, saveStage as saveStageOf } from './save.js';
import { CameraGestures } from './input.js';
import { FramePresenter } from './frames.js';
import { qualityDefaults, knobBounds, isAutoError, QualityModeLog } from './quality.js';
import { createClientState, controlsFromHello, numParam } from './clientState.js';
import { InputSender, INPUT_HZ } from './sender.js';
import { StageView } from './view.js';
import { bindDescControls } from './descControls.js';
import { RateMeter } from './ratemeter.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const wsUrl = params.get('ws') ?? `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/api/v1/stream`;

// ---- the parts, each owning its own state; what they share is passed to them -----------------
const { state, urlPatch } = createClientState(params);
const qlog = new QualityModeLog();
const camera = new OrbitCamera();
const adaptive = new AdaptiveQuality({ targetFps: numParam(params, 'target', 20) });
adaptive.enabled = params.get('adaptive') !== '0';
adaptive.userJpeg = urlPatch.jpeg_quality ?? 85;
const stats = new Stats($('stats'));
const conn = new Connection(wsUrl);
const toast = createToast($('toast'));
const canvas = $('canvas');
const grid = $('grid');
const view = new StageView({ state, canvas, grid, area: $('stage-area'), label: $('stage-label'),
  lastShown: () => presenter.shown });
const sender = new InputSender({ conn, state, camera, adaptive, qlog, wantedSize: (s) => view.wantedSize(s),
  subscribed: () => view.subscribed(), lowFirst: params.get('lowfirst') !== '0' });
// The desc a new session starts with (before the first hello the controls hold nothing yet).
conn.makeSession = () => sender.makeSession(performance.now(), urlPatch);
addEventListener('pagehide', () => conn.endSession());
const { drawn } = view;
// For tests and the console; shownPayloads(): the encoded bytes of the frame on screen, by stage.
window.bodhi = { state, drawn, conn, stats, adaptive, camera, qlog, sender, toast: (m) => toast(m), viewDpr: () => view.dpr(),
  shownPayloads: () => (presenter.shown ? [...presenter.shown.group.stages.values()].map((f) => f.payload) : []) };

function stageIndex(name) { return state.stageNames.indexOf(name); }
function sizeCanvases() { view.sizeCanvases(); }

// ---- frames: assemble all stages of one frame id, decode off the main thread, draw together ---
const presenter = new FramePresenter({
  decode: (f) => f.decoded ?? createImageBitmap(new Blob([f.payload], { type: f.mime })),
  // A frame of the input already on screen (a still refinement) while newer input is on its way
  // is out of date before it is decoded: skipped, so the input's frame never waits behind it.
  isStale: (group) => {
    const first = group.stages.values().next().value;
    const stale = drawn.count > 0 && first.inputSeq === drawn.inputSeq && first.inputSeq < conn.sentSeq();
    if (stale) drawn.skippedStale = (drawn.skippedStale ?? 0) + 1;
    return stale;
  },
  isNewer: (group) => group.frameId > drawn.frameId,
  draw: (group, bitmaps) => frameShown(group, bitmaps),
  onError: (e) => toast(`decode failed: ${e.message}`),
});
const assembler = new FrameAssembler((group) => presenter.push(group));

// ---- video: H.264 units go to one WebCodecs decoder, every one of them, in order -------------
const video = new VideoStream({
  askKeyframe: () => conn.sendRaw({ type: 'keyframe' }),
  onError: (m) => console.warn(m),
});
const videoRate = new RateMeter();

/**
 * Where a binary frame message of the stream becomes pixels: each one, parsed (protocol.js
 * parseFrame: the header, its size from the header itself, and the payload), comes here. Still
 * images (JPEG, PNG, EXR) are grouped by frame id and drawn by the presenter (frames.js); a payload of
 * another kind would branch off here to a presenter of its own.
 */
function onFrameMessage(f) {
  if (f.format === 'h264') {
    // Decoded now, whether or not it is drawn: the next unit is coded against this one.
    f.decoded = video.decode(f);
    videoRate.add(performance.now(), f.payloadBytes);
    stats.extra.codec = `H.264 ${video.codec ?? ''}, ${videoRate.mbps(performance.now()).toFixed(1)} Mbit/s `
      + `(cap ${(f.bitrateKbps / 1000).toFixed(1)}), decode ${video.decodeMs.toFixed(1)} ms`;
  } else if (f.stageIndex === stageIndex('final')) {
    stats.extra.codec = f.format.toUpperCase();
  }
  assembler.push(f);
}

/** A frame is on screen: the stats, the adaptive rule and the pixel ratio hear of it. */
function frameShown(group, bitmaps) {
  const now = performance.now();
  const { first, latency, refined } = view.show(group, bitmaps, now, (seq) => qlog.modeAt(seq));
  stats.extra['last frame'] = (drawn.qualityMode === 'auto' ? 'quality=auto (server-chosen knobs)'
    : drawn.qualityMode === 'knobs' ? 'explicit knobs' : '–') + (refined ? ', refined at rest' : '');
  stats.frame(now, group, latency);
  adaptive.frame(now, latency, first.renderMs + first.encodeMs);
  if (!refined && drawn.count > 2 && !adaptive.interacting(now)) view.fitDpr(first); // the first ones compile shaders
  updatePending();
}

/** "Rendering…" while live and the view does not show every input yet: before the first frame,
 *  with input not sent yet, or sent and its frame not back. */
function updatePending() {
  const el = $('pending');
  const first = drawn.count === 0;
  const waiting = conn.state === 'live'
    && (first || sender.pending() || (drawn.inputSeq ?? 0) < conn.sentSeq());
  if (el.hidden === waiting) el.hidden = !waiting;
  const text = first ? 'Rendering the first frame…' : 'Rendering…';
  const label = $('pending-text');
  if (waiting && label.textContent !== text) label.textContent = text;
  document.body.dataset.pending = waiting ? '1' : '0';
}
setInterval(updatePending, 50);

// ---- sending (sender.js): bounded rate, everything coalesced ----------------------------------
function pump() {
  const r = sender.pump(performance.now());
  if (!r) return;
  const { t, mode } = r;
  stats.extra.quality = `${t.still ? 'still' : 'drag'} · scale ${(t.scale * 100).toFixed(0)}% · ${mode === 'auto' ? 'quality=auto' : `jpeg ${t.jpeg}`}`;
}
setInterval(pump, 1000 / INPUT_HZ / 2);

// ---- connection ------------------------------------------------------------------------------
conn.addEventListener('frame', (e) => onFrameMessage(e.detail));
conn.addEventListener('state', (e) => {
  document.body.dataset.conn = e.detail.state;
  updateBanner();
});
conn.addEventListener('closed', () => {
  video.close(); // a new socket starts its stream with a key frame
  assembler.reset();
  presenter.reset();
  drawn.frameId = -1; // a restarted server counts frame ids from the start again
});
conn.addEventListener('message', (e) => {
  const m = e.detail;
  if (m.type === 'hello') onHello(m);
  else if (m.type === 'error' && isAutoError(m.error)) autoUnavailable(m.error);
  else if (m.type === 'error') toast(`server: ${m.error?.field ? `${m.error.field}: ` : ''}${m.error?.message ?? 'error'}`);
  else if (m.type === 'stats') stats.extra.dropped = `${m.frames_dropped} of ${m.frames_sent + m.frames_dropped} (rendered ${m.frames_rendered})`;
  else if (m.type === 'session_ended') toast('session ended by the server');
});

function onHello(m) {
  const d = m.desc ?? {};
  if (!state.helloSeen) {
    const c = controlsFromHello(d, urlPatch, qualityDefaults(state.schema));
    Object.assign(state, { desc: c.desc, userJpeg: c.userJpeg, chroma: c.chroma });
    $('chroma444').checked = state.chroma === '444';
    adaptive.userJpeg = state.userJpeg;
    if (d.camera) camera.setHome(d.camera);
    camera.reset();
    state.helloSeen = true;
    syncControls();
    // Until now the controls held no value of the server's: disabled and blank.
    $('controls').disabled = false;
    document.body.dataset.contact = '1';
  }
  sender.helloReceived(d, m.created, performance.now());
}

/** The server has no quality=auto for this scene (or no table): knobs from now on. */
function autoUnavailable(err) {
  if (state.autoStill) setAutoStill(false);
  toast(`quality=auto unavailable, using the knobs: ${err?.message ?? err?.code ?? 'error'}`);
}
conn.addEventListener('session_error', (e) => { if (isAutoError(e.detail)) autoUnavailable(e.detail); });
function setAutoStill(on) {
  state.autoStill = on;
  $('auto-quality').checked = on;
}

function updateBanner() {
  const text = $('conn-text');
  $('conn-retry').hidden = conn.state !== 'disconnected';
  if (conn.state === 'connecting') text.textContent = 'Connecting…';
  else if (conn.state === 'disconnected') {
    const s = Math.max(0, Math.ceil((conn.retryAt - performance.now()) / 1000));
    text.textContent = `Disconnected from the server — reconnecting in ${s} s`;
  }
}
setInterval(updateBanner, 250);
$('conn-retry').addEventListener('click', () => conn.retryNow());

// ---- access token: a server with --token-file answers 401 until the form gives one ------------
// Several requests may be refused at once (the lists at start, the session): each says why, the
// form shows the newest reason once, and nothing is retried until the user submits.
authEvents.addEventListener('needed', (e) => showTokenForm(e.detail.reason));
function showTokenForm(reason) {
  const form = $('token-form');
  // Within one attempt a refusal stands: the requests after it went without a token.
  if (!form.hidden && document.body.dataset.auth === 'refused') reason = 'refused';
  document.body.dataset.auth = reason;
  $('token-state').textContent = reason === 'refused'
    ? 'Token refused: the server did not accept it. Enter another access token.'
    : 'Access token required: this server asks for one.';
  if (form.hidden) {
    form.hidden = false;
    $('token-input').value = '';
    $('token-input').focus();
  }
}
$('token-form').addEventListener('submit', (e) => {
  e.preventDefault();
  const t = $('token-input').value.trim();
  if (!t) return;
  setToken(t);
  $('token-form').hidden = true;
  document.body.dataset.auth = '';
  // The lists were refused too: fetch them again, then (unless the token was refused) the session.
  loadServerLists().then(() => { if ($('token-form').hidden) conn.connect(); });
});

// ---- camera input (input.js): pointer events cover mouse, touch and pen ------------------------
const gestures = new CameraGestures({ camera, adaptive, onChange: () => sender.cameraMoved(performance.now()) });
const pointerOf = (e) => ({ id: e.pointerId, x: e.clientX, y: e.clientY, button: e.button, shiftKey: e.shiftKey });
for (const el of [canvas, grid]) {
  el.addEventListener('pointerdown', (e) => {
    if (!gestures.down(pointerOf(e), performance.now())) return;
    e.currentTarget.setPointerCapture(e.pointerId);
    canvas.focus({ preventScroll: true });
  });
  el.addEventListener('pointermove', (e) => gestures.move(pointerOf(e), e.currentTarget.getBoundingClientRect().height));
  el.addEventListener('pointerup', (e) => gestures.up(e.pointerId, performance.now()));
  el.addEventListener('pointercancel', (e) => gestures.up(e.pointerId, performance.now()));
  el.addEventListener('wheel', (e) => { e.preventDefault(); gestures.wheel(e.deltaY, e.deltaMode); }, { passive: false });
  el.addEventListener('contextmenu', (e) => e.preventDefault());
}
canvas.addEventListener('keydown', (e) => { if (gestures.key(e.key, e.shiftKey)) e.preventDefault(); });

/** Back to the scene's view: a jump, not a move (sent as `cut`: no temporal history carried over). */
function resetCamera() {
  camera.reset();
  sender.cameraJumped(performance.now());
}

// Global shortcuts (not while typing in a form control).
document.addEventListener('keydown', (e) => {
  const t = e.target;
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (t instanceof HTMLElement && t.closest('input, select, textarea, button, summary, #gizmo')) return;
  const k = e.key.toLowerCase();
  if (k === 's') toggleStats();
  else if (k === 'h') togglePanel();
  else if (k === 'f') toggleFullscreen();
  else if (e.key === '?') showHelp();
  else if (k === 'g') setGrid(!state.grid);
  else if (k === 'r' || k === 'home') resetCamera();
  else if (k === 'p') savePng();
  else if (/^[0-9]$/.test(k)) {
    const i = k === '0' ? 9 : +k - 1;
    if (state.stageNames[i]) setStage(state.stageNames[i]);
  } else return;
  e.preventDefault();
});

// ---- controls --------------------------------------------------------------------------------
function setStage(name) {
  state.stage = name;
  $('stage').value = name;
  if (state.grid) setGrid(false);
  sender.mark('stages');
}
function setGrid(on) {
  state.grid = on;
  $('grid-on').checked = on;
  document.body.dataset.mode = on ? 'grid' : 'single';
  grid.hidden = !on;
  sizeCanvases();
  sender.mark('stages');
}
/** Hides or shows the controls panel (the button, H): the view takes the room. */
function togglePanel(force) {
  const hide = force === undefined ? !$('panel').hidden : !force;
  $('panel').hidden = hide;
  document.body.dataset.panel = hide ? 'hidden' : 'shown';
  const b = $('panel-toggle');
  b.setAttribute('aria-expanded', String(!hide));
  b.title = hide ? 'Show the controls (H)' : 'Hide the controls (H)';
  sizeCanvases();
}
$('panel-toggle').addEventListener('click', () => togglePanel());

/** Fullscreen of the view (its toolbar and notices come along), or back. */
async function toggleFullscreen() {
  try {
    if (document.fullscreenElement) await document.exitFullscreen();
    else await $('view').requestFullscreen({ navigationUI: 'hide' });
  } catch (e) {
    toast(`fullscreen unavailable: ${e.message}`);
  }
}
$('fullscreen').addEventListener('click', () => toggleFullscreen());
document.addEventListener('fullscreenchange', () => {
  const on = !!document.fullscreenElement;
  $('fullscreen').setAttribute('aria-pressed', String(on));
  $('fullscreen').textContent = on ? 'Exit fullscreen' : 'Fullscreen';
  sizeCanvases();
});
if (!document.fullscreenEnabled) $('fullscreen').hidden = true;

/** The ? overlay: a modal dialog (Esc or Close shuts it, focus goes back where it was). */
function showHelp() {
  const d = $('help');
  if (!d.open) d.showModal();
}
$('help-open').addEventListener('click', () => showHelp());

/** The small always-visible line: fps, median input-to-frame latency, Mbit/s. */
function updateLinkQuality() {
  const now = performance.now();
  const live = conn.state === 'live';
  const fps = live ? stats.fps(now) : 0;
  const lat = stats.latencyMedian();
  const mbit = live ? (stats.bytesPerSec(now) * 8) / 1e6 : 0;
  const text = live
    ? `${fps.toFixed(fps < 10 ? 1 : 0)} fps · ${lat == null ? '–' : Math.round(lat)} ms · ${mbit.toFixed(mbit < 10 ? 1 : 0)} Mbit/s`
    : conn.state === 'auth' ? 'no access' : conn.state === 'disconnected' ? 'offline' : 'connecting';
  const el = $('link-quality');
  if (el.textContent !== text) el.textContent = text;
}
setInterval(updateLinkQuality, 500);
function toggleStats(force) {
  const el = $('stats');
  el.hidden = force === undefined ? !el.hidden : !force;
  $('stats-on').checked = !el.hidden;
  if (!el.hidden) stats.shown();
}

// ---- the desc's controls (descControls.js): light, sun gizmo, quality knobs --------------------
// A knob edited by hand: the user's choice wins over quality=auto.
const syncControls = bindDescControls({ $, state, sender, adaptive,
  onKnobEdited: () => { if (state.autoStill) setAutoStill(false); } });

$('stage').addEventListener('change', (e) => setStage(e.target.value));
$('grid-on').addEventListener('change', (e) => setGrid(e.target.checked));
$('stats-on').addEventListener('change', (e) => toggleStats(e.target.checked));
$('reset-camera').addEventListener('click', resetCamera);
$('auto-quality').checked = state.autoStill;
$('auto-quality').addEventListener('change', (e) => { state.autoStill = e.target.checked; });
$('chroma444').checked = state.chroma === '444';
$('chroma444').addEventListener('change', (e) => { state.chroma = e.target.checked ? '444' : '420'; sender.mark('chroma'); });
$('adaptive').checked = adaptive.enabled;
$('adaptive').addEventListener('change', (e) => { adaptive.enabled = e.target.checked; });
$('res-scale').value = String(state.resScale);
$('res-scale').addEventListener('change', (e) => { state.resScale = +e.target.value; });
$('stream-fps').value = String(state.streamFps);
$('stream-fps').addEventListener('change', (e) => {
  state.streamFps = +e.target.value;
  sender.sendStreamSettings();
});
$('video').addEventListener('change', (e) => {
  state.video = e.target.checked;
  sender.mark('format');
});
videoSupported().then((ok) => {
  $('video').disabled = !ok;
  $('video-note').textContent = ok ? '' : 'this browser has no H.264 decoder (WebCodecs): JPEG frames';
  if (ok && params.get('video') !== '0') {
    state.video = true;
    $('video').checked = true;
    sender.mark('format');
  }
});
$('refine-still').checked = state.refine;
$('refine-still').addEventListener('change', (e) => {
  state.refine = e.target.checked;
  sender.sendStreamSettings();
});
$('save-png').addEventListener('click', () => savePng());
$('save-exr').addEventListener('click', () => saveStage($('exr-stage').value, 'exr'));

function fillStageLists() {
  const opts = (sel) => sel.replaceChildren(...state.stageNames.map((n, i) => {
    const o = document.createElement('option');
    o.value = n;
    o.textContent = `${n} (key ${(i + 1) % 10})`;
    return o;
  }));
  opts($('stage'));
  opts($('exr-stage'));
  $('stage').value = state.stage;
  $('exr-stage').value = state.stage;
  const fs = $('grid-stages');
  fs.replaceChildren(fs.querySelector('legend') ?? document.createElement('legend'), ...state.stageNames.map((n) => {
    const l = document.createElement('label');
    const c = document.createElement('input');
    c.type = 'checkbox';
    c.value = n;
    c.checked = state.gridStages.includes(n);
    c.addEventListener('change', () => {
      state.gridStages = [...fs.querySelectorAll('input:checked')].map((x) => x.value);
      if (!state.gridStages.length) { c.checked = true; state.gridStages = [n]; }
      sizeCanvases();
      sender.mark('stages');
    });
    l.append(c, ` ${n}`);
    return l;
  }));
  fs.querySelector('legend').textContent = 'Grid stages';
}

// ---- save (save.js: REST render of the session's desc at full size) ---------------------------
const saver = { conn, state, fullSize: () => view.fullSize(), toast, fetch: authFetch };
function saveStage(stage, format) { return saveStageOf(saver, stage, format); }
function savePng() { saveStage(state.grid ? 'final' : state.stage, 'png'); }

// ---- start -----------------------------------------------------------------------------------
async function loadServerLists() {
  try {
    const [st, sc, info, schema] = await Promise.all(['/api/v1/stages', '/api/v1/scenes', '/api/v1/info', '/api/v1/schema']
      .map((p) => authFetch(p).then((r) => (r.ok ? r.json() : null)).catch(() => null)));
    if (schema) {
      state.schema = schema;
      // Slider bounds come from the server's one definition of the ranges.
      for (const [name, b] of Object.entries(knobBounds(schema))) {
        const el = document.getElementById(`q-${name}`);
        if (el?.type === 'range') Object.assign(el, { min: String(b.min), max: String(b.max) });
      }
    }
    if (st) state.stageNames = stageNamesFrom(st);
    const skies = sc?.skies ?? ['default'];
    $('sky').replaceChildren(...skies.map((s) => Object.assign(document.createElement('option'), { value: s, textContent: s })));
    if (info) {
      state.maxSide = Math.min(state.maxSide, info.limits?.max_image_side ?? 4096);
      $('server-info').textContent = `${info.name} ${info.version} · ${info.gl_renderer ?? ''} · scene ${info.scene}`;
      stats.gpuJpeg = info.encoder?.jpeg === 'gpu_jpeg';
    }
  } catch { /* the stream still works: stages by index, the default sky */ }
  fillStageLists();
  if (state.desc) syncControls();
}

new ResizeObserver(() => sizeCanvases()).observe($('stage-area'));
// devicePixelRatio changes (zoom, another monitor): a media query for the current ratio fires once.
(function watchDpr() {
  matchMedia(`(resolution: ${window.devicePixelRatio}dppx)`).addEventListener('change', () => { sizeCanvases(); watchDpr(); }, { once: true });
}());
setInterval(() => { stats.render(); }, 250);
// /metrics only feeds the overlay's chart: polled while it is shown and the stream is live (a
// server that is down would otherwise cost a console error a second).
setInterval(() => {
  if (conn.state !== 'live') return;
  if (stats.visible()) stats.pollMetrics('');
  conn.sendRaw({ type: 'stats' });
}, 1000);

takeTokenFromHash();
fillStageLists();
setGrid(state.grid);
toggleStats(params.get('stats') === '1');
// A phone's screen is the view's first: the panel starts folded away there (?panel=1 shows it).
togglePanel(params.has('panel') ? params.get('panel') !== '0' : !matchMedia('(max-width: 700px)').matches);
loadServerLists().then(() => conn.connect());
