// The panel's controls of the FrameDesc the client owns: the light (sun gizmo and sliders, colour,
// point lights, exposure, sky) and every quality knob, plus the JPEG quality and the adaptive
// target. Each control writes state.desc (or the adaptive rule) and marks what changed on the
// sender; the sync function it returns shows what state.desc holds (after the server's hello).
// What they change comes in explicitly; nothing is kept here but the sliders' sync functions.
import { sunAngles, sunDirection, rgbToHex, hexToRgb } from './sun.js';

const QUALITY_SLIDERS = [['poisson_taps'], ['poisson_radius', 1], ['bleed_reduction', 2], ['ssao_samples'],
  ['ssao_radius', 2], ['ssao_blur_taps'], ['parallax_scale', 3], ['supersample']]; // [knob, decimals]
const QUALITY_SWITCHES = ['edge_blur', 'parallax', 'compute_passes', 'sky_occlusion'];

/** A range input `id` and its `${id}-out`: writes through `write`; returns its sync function. */
function bindRange($, id, read, write, fmt = (v) => String(v)) {
  const el = $(id);
  const out = $(`${id}-out`);
  const show = () => { if (out) out.textContent = fmt(+el.value); };
  el.addEventListener('input', () => { write(+el.value); show(); });
  return () => { el.value = read(); show(); };
}

/** The sun gizmo (drag, arrow keys) and the azimuth/elevation sliders; returns its sync function. */
function bindSun($, state, lightChanged) {
  const angles = () => sunAngles(state.desc.light.direction);
  const show = () => {
    const { az, el } = angles();
    const rad = 46 * (1 - el / 90);
    const a = (az * Math.PI) / 180;
    $('gizmo-sun').setAttribute('cx', (Math.sin(a) * rad).toFixed(1));
    $('gizmo-sun').setAttribute('cy', (Math.cos(a) * rad).toFixed(1));
    $('azimuth').value = Math.round(az);
    $('elevation').value = Math.round(el);
    $('azimuth-out').textContent = `${Math.round(az)}°`;
    $('elevation-out').textContent = `${Math.round(el)}°`;
    // The gizmo is a two-way slider: its value is the azimuth, its text says both.
    $('gizmo').setAttribute('aria-valuenow', String(Math.round(az)));
    $('gizmo').setAttribute('aria-valuetext', `azimuth ${Math.round(az)}°, elevation ${Math.round(el)}°`);
  };
  const setSun = (az, el) => {
    state.desc.light.direction = sunDirection(az, el);
    lightChanged();
    show();
  };
  const gz = $('gizmo');
  const point = (e) => {
    const r = gz.getBoundingClientRect();
    const x = ((e.clientX - r.left) / r.width) * 100 - 50;
    const y = ((e.clientY - r.top) / r.height) * 100 - 50;
    setSun((Math.atan2(x, y) * 180) / Math.PI, 90 * (1 - Math.min(1, Math.hypot(x, y) / 46)));
  };
  gz.addEventListener('pointerdown', (e) => { if (!state.desc) return; gz.setPointerCapture(e.pointerId); point(e); });
  gz.addEventListener('pointermove', (e) => { if (gz.hasPointerCapture(e.pointerId)) point(e); });
  gz.addEventListener('keydown', (e) => {
    if (!state.desc) return;
    const { az, el } = angles();
    const m = { ArrowLeft: [-5, 0], ArrowRight: [5, 0], ArrowUp: [0, 5], ArrowDown: [0, -5] }[e.key];
    if (!m) return;
    e.preventDefault();
    setSun(az + m[0], el + m[1]);
  });
  $('azimuth').addEventListener('input', (e) => setSun(+e.target.value, angles().el));
  $('elevation').addEventListener('input', (e) => setSun(angles().az, +e.target.value));
  return show;
}

/** The quality knobs' sliders, picker and switches; returns their sync functions. */
function bindQuality($, state, knobEdited) {
  const q = () => state.desc.quality;
  const syncers = QUALITY_SLIDERS.map(([k, decimals]) => {
    const int = decimals === undefined;
    return bindRange($, `q-${k}`, () => q()[k], (v) => { q()[k] = int ? Math.round(v) : v; knobEdited(); },
      (v) => (int ? String(v) : v.toFixed(decimals)));
  });
  $('q-shadow_map_size').addEventListener('change', (e) => { q().shadow_map_size = +e.target.value; knobEdited(); });
  for (const k of QUALITY_SWITCHES) {
    $(`q-${k}`).addEventListener('change', (e) => { q()[k] = e.target.checked; knobEdited(); });
  }
  syncers.push(() => {
    $('q-shadow_map_size').value = String(q().shadow_map_size);
    for (const k of QUALITY_SWITCHES) $(`q-${k}`).checked = !!q()[k];
  });
  return syncers;
}

/**
 * Binds the controls. `$` finds an element by id; state (clientState.js), sender (sender.js),
 * adaptive (AdaptiveQuality); onKnobEdited() hears of a knob edited by hand. Returns sync().
 */
export function bindDescControls({ $, state, sender, adaptive, onKnobEdited }) {
  // Each slider's <output> is a live region: named after its slider, so what is announced says
  // what changed ("Exposure value: 1.25").
  for (const out of document.querySelectorAll('#panel output[for]')) {
    const el = $(out.htmlFor.value);
    const name = el?.labels?.[0]?.firstChild?.textContent?.trim();
    if (name) out.setAttribute('aria-label', `${name} value`);
  }
  // Light sliders and the gizmo are drags too: adaptive quality treats them like camera input.
  const lightChanged = () => sender.lightMoved(performance.now());
  const d = () => state.desc;
  const syncers = [
    bindSun($, state, lightChanged),
    bindRange($, 'light-intensity', () => d().light.intensity, (v) => { d().light.intensity = v; lightChanged(); }, (v) => v.toFixed(1)),
    bindRange($, 'pl-count', () => d().point_lights.count, (v) => { d().point_lights.count = v; lightChanged(); }),
    bindRange($, 'pl-intensity', () => d().point_lights.intensity, (v) => { d().point_lights.intensity = v; lightChanged(); }, (v) => v.toFixed(1)),
    bindRange($, 'exposure', () => d().exposure, (v) => { d().exposure = v; lightChanged(); }, (v) => v.toFixed(2)),
    bindRange($, 'jpeg', () => state.userJpeg, (v) => { state.userJpeg = v; adaptive.userJpeg = v; }),
    bindRange($, 'target-fps', () => adaptive.o.targetFps, (v) => { adaptive.o.targetFps = v; }),
    ...bindQuality($, state, () => { sender.mark('quality'); onKnobEdited(); }),
  ];
  $('light-color').addEventListener('input', (e) => { d().light.color = hexToRgb(e.target.value); lightChanged(); });
  $('sky').addEventListener('change', (e) => { d().sky = e.target.value; sender.mark('light'); });
  return () => {
    for (const s of syncers) s();
    $('light-color').value = rgbToHex(d().light.color);
    $('sky').value = d().sky;
  };
}
