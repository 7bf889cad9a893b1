// The stage area: the single view's canvas and the grid of stage cells, their backing stores
// (CSS size x capped device pixel ratio), drawing a decoded frame's stages into them, and the
// record of what is on screen (`drawn`, which the tests read too). Owns the grid cells and the
// column count; reads the client state it is given (sizing.js has the arithmetic).
import { subscribedStages } from './stages.js';
import { gridColumns, imageCssSize, cappedDpr, dprCapAfter, wantedSize as sizeFor } from './sizing.js';

// A still frame that costs the server more than this lowers the pixel ratio asked for, towards 1.
export const STILL_BUDGET_MS = 1000;

function setBacking(c, dpr) {
  const r = c.getBoundingClientRect();
  const w = Math.max(1, Math.round(r.width * dpr));
  const h = Math.max(1, Math.round(r.height * dpr));
  if (c.width === w && c.height === h) return false; // assigning clears the canvas: only on change
  c.width = w;
  c.height = h;
  return true;
}

/** Draws `bmp` into canvas `c` (2D context `g`), letterboxed in black. */
export function drawFit(c, g, bmp) {
  const s = Math.min(c.width / bmp.width, c.height / bmp.height);
  const w = bmp.width * s;
  const h = bmp.height * s;
  g.fillStyle = '#000';
  g.fillRect(0, 0, c.width, c.height);
  g.imageSmoothingQuality = 'high';
  g.drawImage(bmp, (c.width - w) / 2, (c.height - h) / 2, w, h);
}

export class StageView {
  /**
   * state (clientState.js); canvas, grid, area (#stage-area) and label (#stage-label) elements;
   * lastShown() -> {group, bitmaps} on screen (repainted stretched until a frame of a new size
   * arrives); dpr() the screen's device pixel ratio.
   */
  constructor({ state, canvas, grid, area, label, lastShown, dpr = () => window.devicePixelRatio }) {
    Object.assign(this, { state, canvas, grid, area, label, lastShown, screenDpr: dpr });
    this.ctx = canvas.getContext('2d');
    this.cells = new Map(); // stage name -> {fig, canvas, ctx, cap}
    this.cols = 1;
    this.drawn = { frameId: -1, count: 0, stages: [], width: 0, height: 0, latency: null };
  }

  subscribed() { return subscribedStages(this.state); }

  layoutGrid() {
    const names = this.subscribed();
    const r = this.area.getBoundingClientRect();
    this.cols = gridColumns(names.length, r.width, r.height);
    this.grid.style.gridTemplateColumns = `repeat(${this.cols}, 1fr)`;
    if ([...this.cells.keys()].join() === names.join()) return;
    this.cells = new Map();
    this.grid.replaceChildren(...names.map((name) => {
      const fig = document.createElement('figure');
      fig.dataset.stage = name;
      const c = document.createElement('canvas');
      const cap = document.createElement('figcaption');
      cap.textContent = name;
      fig.append(c, cap);
      this.cells.set(name, { fig, canvas: c, ctx: c.getContext('2d'), cap });
      return fig;
    }));
  }

  /** The CSS-pixel size of one rendered image (the view, or one grid cell). */
  cssSize() {
    return imageCssSize(this.area.getBoundingClientRect(), this.state.grid, this.subscribed().length, this.cols);
  }

  /** The device pixel ratio the view is rendered for: the screen's, capped (state.dprCap). */
  dpr() { return cappedDpr(this.screenDpr(), this.state.dprCap); }

  /** The image size to ask for: view × capped DPR × user scale × adaptive scale, clamped. */
  wantedSize(adaptiveScale) {
    const { state } = this;
    return sizeFor({ css: this.cssSize(), dpr: this.dpr(), resScale: state.resScale, adaptiveScale,
      maxSide: state.maxSide, supersample: state.desc?.quality?.supersample });
  }

  /** The single view's size at full quality (not the adaptive one), for a saved stage. */
  fullSize() {
    const g = this.state.grid;
    this.state.grid = false;
    const full = this.wantedSize(1);
    this.state.grid = g;
    return full;
  }

  /** A still frame's server cost over the budget lowers the ratio asked for (never below 1). */
  fitDpr(first) {
    const cap = dprCapAfter(first, this.dpr(), STILL_BUDGET_MS);
    if (cap == null) return;
    this.state.dprCap = cap;
    this.sizeCanvases();
  }

  sizeCanvases() {
    const dpr = this.dpr();
    let changed = setBacking(this.canvas, dpr);
    if (this.state.grid) {
      this.layoutGrid();
      for (const cell of this.cells.values()) changed = setBacking(cell.canvas, dpr) || changed;
    }
    // Until the frame of the new size arrives, show the last one stretched to fit.
    const shown = this.lastShown();
    if (changed && shown) this.paint(shown.group, shown.bitmaps);
  }

  /** Draws a decoded frame: every subscribed stage into its grid cell, or the picked stage. */
  paint(group, bitmaps) {
    const { state } = this;
    const names = [];
    const single = bitmaps.find(([f]) => state.stageNames[f.stageIndex] === state.stage) ?? bitmaps[bitmaps.length - 1];
    for (const [f, bmp] of bitmaps) {
      const name = state.stageNames[f.stageIndex] ?? `stage ${f.stageIndex}`;
      names.push(name);
      const cell = this.cells.get(name);
      if (state.grid && cell) {
        drawFit(cell.canvas, cell.ctx, bmp);
        cell.fig.dataset.frameId = String(group.frameId);
        cell.cap.textContent = `${name} · #${group.frameId}`;
      } else if (!state.grid && f === single[0]) {
        drawFit(this.canvas, this.ctx, bmp);
        this.canvas.dataset.stage = name;
        this.canvas.dataset.frameId = String(group.frameId);
        this.label.textContent = `${name} · ${f.width}×${f.height} · #${group.frameId}`;
      }
    }
    return names;
  }

  /**
   * Paints a frame and records it in `drawn`. `modeAt(seq)`: the quality mode input `seq` asked
   * for (QualityModeLog.modeAt). Returns {first (its first stage), latency (ms from its input's send, or
   * null), refined (a second frame of the same input: the server's still refinement)}.
   */
  show(group, bitmaps, now, modeAt) {
    const { drawn, state } = this;
    const first = group.stages.values().next().value;
    const latency = first.sentAt != null ? now - first.sentAt : null;
    // On change only, a second frame of the same input is the server's still refinement.
    const refined = state.refine && !state.streamFps && first.inputSeq === drawn.inputSeq && drawn.count > 0;
    const names = this.paint(group, bitmaps);
    if (drawn.count === 0) drawn.firstSize = { width: first.width, height: first.height };
    Object.assign(drawn, { frameId: group.frameId, inputSeq: first.inputSeq, count: drawn.count + 1, stages: names,
      width: first.width, height: first.height, latency, mode: state.grid ? 'grid' : 'single', qualityMode: modeAt(first.inputSeq), refined });
    return { first, latency, refined };
  }
}
