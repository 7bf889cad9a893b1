// How big a frame the client asks for: the view's CSS size (or one grid cell's), the screen's
// device pixel ratio capped, the user's and the adaptive scale, the server's longest side. Pure
// functions of what they are given (main.js passes its state explicitly), so node tests them.

/** Columns of a grid of `n` cells in a `width` x `height` area that make 16:9 cells largest. */
export function gridColumns(n, width, height) {
  let best = 1;
  let bestArea = 0;
  for (let c = 1; c <= n; c++) {
    const rows = Math.ceil(n / c);
    const fit = Math.min(width / c, (height / rows) * (16 / 9));
    if (fit > bestArea) { bestArea = fit; best = c; }
  }
  return best;
}

/** The CSS size of one image: the whole area, or one of `n` grid cells in `cols` columns (4 px gaps). */
export function imageCssSize(area, grid, n, cols) {
  if (!grid) return { w: area.width, h: area.height };
  const rows = Math.ceil(n / cols);
  return { w: (area.width - 4 * (cols + 1)) / cols, h: (area.height - 4 * (rows + 1)) / rows };
}

/** The device pixel ratio rendered for: the screen's, at most `cap` (never below 1 for the cap). */
export function cappedDpr(screenDpr, cap) {
  return Math.min(screenDpr || 1, Math.max(1, cap));
}

/**
 * The lower cap after a still frame cost `first` (server ms: gpu, render, encode) over `budgetMs`,
 * cost going with pixels (the square of the ratio), in quarter steps; null to keep the cap.
 */
export function dprCapAfter(first, dpr, budgetMs) {
  const cost = Math.max(first.gpuMs, first.renderMs) + first.encodeMs;
  if (dpr <= 1 || !(cost > budgetMs)) return null;
  return Math.max(1, Math.floor(dpr * Math.sqrt(budgetMs / cost) * 4) / 4);
}

/**
 * The image size to ask for: `css` x `dpr` x `resScale` x `adaptiveScale`, the longer side at most
 * `maxSide` / supersample (the server renders supersample x the size), even sides of at least 16.
 */
export function wantedSize({ css, dpr, resScale, adaptiveScale, maxSide, supersample }) {
  let s = dpr * resScale * adaptiveScale;
  const k = Math.max(1, Math.round(supersample ?? 1));
  const side = Math.max(16, Math.floor(maxSide / k));
  const longest = Math.max(css.w, css.h) * s;
  if (longest > side) s *= side / longest;
  // Even sides: H.264's 4:2:0 has no half blocks (and a JPEG does not mind).
  const clamp = (v) => 2 * Math.round(Math.max(16, Math.min(side, v)) / 2);
  return { width: clamp(css.w * s), height: clamp(css.h * s) };
}
