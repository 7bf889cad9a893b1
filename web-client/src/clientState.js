// The client's own state, made once from the page's URL and then passed explicitly to whatever
// reads or changes it (no module keeps a copy). `state` holds what the controls own and what goes
// into the FrameDesc; `urlPatch` is ?patch=, the desc fields the URL asked for. No DOM here, so
// node tests it.

// The grid's default choice of stages (a view preference; the stage list is the server's).
export const DEFAULT_GRID = ['depth', 'normals', 'shadow', 'diffuse', 'specular', 'composite', 'ssao', 'final'];
// Pixels asked for per CSS pixel, at most: past 2 a phone's extra pixels (DPR 3: 2.25x those of
// DPR 2) cost the renderer and the link more than they show (?dpr= sets the cap).
export const DPR_CAP = 2;

/** ?name=number, or `fallback` when absent or not a finite number. */
export function numParam(params, name, fallback) {
  return params.has(name) && Number.isFinite(+params.get(name)) ? +params.get(name) : fallback;
}

/** The client state from the page's URL parameters (a URLSearchParams). */
export function createClientState(params) {
  let urlPatch = {};
  try { urlPatch = params.has('patch') ? JSON.parse(params.get('patch')) : {}; } catch { /* ignored */ }
  if (!urlPatch || typeof urlPatch !== 'object' || Array.isArray(urlPatch)) urlPatch = {};
  const state = {
    // H.264 through WebCodecs when this browser decodes it (checked at start; ?video=0: never).
    video: false,
    stageNames: [], // from /api/v1/stages (stages.js)
    stage: params.get('stage') ?? 'final',
    grid: params.get('grid') === '1',
    gridStages: params.get('gridstages')?.split(',') ?? DEFAULT_GRID,
    // The FrameDesc fields the controls own; filled from the server's hello, re-sent on reconnect.
    desc: null,
    userJpeg: 85,
    // jpeg_chroma: '444' keeps full-resolution colour (about a fifth more bytes)
    chroma: urlPatch.jpeg_chroma != null ? String(urlPatch.jpeg_chroma) : '420',
    resScale: numParam(params, 'scale', 1),
    maxSide: numParam(params, 'max', 4096), // cap on the longer side we ask for (tests, slow servers)
    streamFps: numParam(params, 'fps', 0),
    // Still refinement: a view at rest comes once more supersampled as JPEG 95 4:4:4 (refine_ms).
    refine: params.get('refine') !== '0',
    dprCap: numParam(params, 'dpr', DPR_CAP),
    helloSeen: false,
    // Still frames ask for quality=auto; a hand-edited knob turns it off. Knobs given in ?patch=
    // are a choice too: they win over auto unless ?auto=1 says otherwise.
    autoStill: params.has('auto') ? params.get('auto') !== '0'
      : !(urlPatch.quality && typeof urlPatch.quality === 'object'),
    schema: null, // /api/v1/schema, once loaded
  };
  return { state, urlPatch };
}

/** Deep merge of plain objects: `b`'s defined fields over `a`'s (arrays replace). Returns `a`. */
export function merge(a, b) {
  for (const [k, v] of Object.entries(b ?? {})) {
    if (v === undefined) continue;
    if (v && typeof v === 'object' && !Array.isArray(v) && a[k] && typeof a[k] === 'object') merge(a[k], v);
    else a[k] = v;
  }
  return a;
}

/**
 * What the controls start from once the server's first hello came: its desc (`d`), with
 * ?patch= (`urlPatch`) over it and `defaultQuality` (from the schema) where the server sent no
 * knobs. Returns { desc, userJpeg, chroma }.
 */
export function controlsFromHello(d, urlPatch, defaultQuality) {
  const desc = merge({
    light: d.light ?? { direction: [-0.45, -0.8, -0.4], color: [1, 0.95, 0.88], intensity: 3 },
    point_lights: d.point_lights ?? { count: 12, intensity: 1.5, radius: 1.6 },
    exposure: d.exposure ?? 1,
    sky: d.sky ?? 'default',
    quality: d.quality && typeof d.quality === 'object' ? d.quality : defaultQuality,
  }, { light: urlPatch.light, point_lights: urlPatch.point_lights, quality: urlPatch.quality });
  if (urlPatch.exposure != null) desc.exposure = urlPatch.exposure;
  if (urlPatch.sky != null) desc.sky = urlPatch.sky;
  return {
    desc,
    userJpeg: urlPatch.jpeg_quality ?? d.jpeg_quality ?? 85,
    chroma: String(urlPatch.jpeg_chroma ?? d.jpeg_chroma ?? '420'),
  };
}
