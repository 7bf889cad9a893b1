// Stats overlay: fps, input-to-frame latency, bytes/s, server timings, and a live uPlot chart of
// per-pass GPU milliseconds (from GET /metrics: bodhi_pass_gpu_seconds_sum/count deltas per poll).
import uPlot from 'uplot';
import { authHeaders } from './auth.js';
import 'uplot/dist/uPlot.min.css';
import { parsePassMetrics } from './protocol.js';
import { tickLabels } from './chartfmt.js';

const WINDOW_MS = 2000;
const LONG_WINDOW_MS = 5000;
const POINTS = 60;
const PALETTE = ['#e6194b', '#3cb44b', '#ffe119', '#4363d8', '#f58231', '#911eb4', '#46f0f0',
  '#f032e6', '#bcf60c', '#fabebe', '#008080', '#e6beff', '#9a6324', '#aaffc3', '#808000'];

export class Stats {
  constructor(root) {
    this.root = root;
    this.text = root.querySelector('#stats-text');
    this.chartEl = root.querySelector('#stats-chart');
    this.frames = []; // {t, bytes}
    this.latencies = [];
    this.lastLatency = null;
    this.last = null; // last frame header
    this.server = {};
    this.passNames = [];
    this.prevMetrics = null;
    this.series = null; // [xs, ...per pass]
    this.plot = null;
    this.t0 = performance.now();
    this.extra = {};
    this.gpuJpeg = false; // the server encodes JPEG finals on the GPU (GET /api/v1/info)
  }

  frame(now, group, latencyMs) {
    let bytes = 0;
    for (const f of group.stages.values()) bytes += f.bytes;
    this.frames.push({ t: now, bytes });
    if (latencyMs != null) {
      this.lastLatency = latencyMs;
      this.latencies.push(latencyMs);
      if (this.latencies.length > 30) this.latencies.shift();
    }
    this.last = group.stages.values().next().value;
    this.last.frameBytes = bytes;
    // Encode time of the frame: the sum over its stages (each stage is encoded on its own).
    this.last.frameEncodeMs = [...group.stages.values()].reduce((s, f) => s + f.encodeMs, 0);
  }

  /** Frames received in the last 2 s; over the last 5 s when that holds fewer than 3 (slow renderers). */
  fps(now = performance.now()) {
    this.trim(now);
    const recent = this.frames.filter((f) => f.t >= now - WINDOW_MS).length;
    return recent >= 3 ? recent / (WINDOW_MS / 1000) : this.frames.length / (LONG_WINDOW_MS / 1000);
  }
  bytesPerSec(now = performance.now()) {
    this.trim(now);
    const recent = this.frames.filter((f) => f.t >= now - WINDOW_MS);
    const [list, w] = recent.length >= 3 ? [recent, WINDOW_MS] : [this.frames, LONG_WINDOW_MS];
    return list.reduce((s, f) => s + f.bytes, 0) / (w / 1000);
  }
  latencyMedian() {
    if (!this.latencies.length) return null;
    const s = [...this.latencies].sort((a, b) => a - b);
    return s[s.length >> 1];
  }
  trim(now) {
    while (this.frames.length && this.frames[0].t < now - LONG_WINDOW_MS) this.frames.shift();
  }

  /** Polls /metrics; each poll adds one point per pass: mean GPU ms over the frames since the last. */
  async pollMetrics(base) {
    let text;
    try {
      // Never prompts: the overlay is optional, and a server may keep /metrics private.
      const r = await fetch(`${base}/metrics`, { cache: 'no-store', headers: authHeaders() });
      if (!r.ok) return;
      text = await r.text();
    } catch { return; }
    const m = parsePassMetrics(text);
    const prev = this.prevMetrics;
    this.prevMetrics = m;
    if (!prev) return;
    const names = Object.keys(m);
    if (!names.length) return;
    if (!this.plot || names.some((n) => !this.passNames.includes(n))) this.makePlot(names);
    const x = (performance.now() - this.t0) / 1000;
    let any = false;
    const ys = this.passNames.map((n) => {
      const dc = (m[n]?.count ?? 0) - (prev[n]?.count ?? 0);
      if (dc <= 0) return null;
      any = true;
      return ((m[n].sum - (prev[n]?.sum ?? 0)) / dc);
    });
    // Idle: one gap marks it; no new points until frames render again.
    if (!any && this.series[0].length && this.series[1].at(-1) == null) return;
    this.series[0].push(x);
    ys.forEach((y, i) => this.series[i + 1].push(y));
    if (this.series[0].length > POINTS) this.series.forEach((s) => s.shift());
    this.lastPasses = Object.fromEntries(this.passNames.map((n, i) => [n, ys[i]]));
    if (this.visible()) this.redraw();
  }

  /** New data; the legend shows the newest point unless the mouse is over the chart. */
  redraw() {
    this.plot.setData(this.series);
    if (this.plot.cursor.left == null || this.plot.cursor.left < 0) this.plot.setLegend({ idx: this.series[0].length - 1 });
  }

  makePlot(names) {
    this.passNames = names;
    this.series = [[], ...names.map(() => [])];
    if (this.plot) this.plot.destroy();
    const opts = {
      width: 300,
      height: 120,
      title: 'GPU ms per pass',
      scales: { x: { time: false } },
      axes: [
        { stroke: '#aaa', grid: { stroke: '#333' }, size: 28, values: (u, v, a, space, incr) => tickLabels(v, incr, 's') },
        { stroke: '#aaa', grid: { stroke: '#333' }, size: 44, values: (u, v, a, space, incr) => tickLabels(v, incr) },
      ],
      legend: { show: true, live: true },
      cursor: { show: true, points: { show: false } },
      // The time series stays out of the legend (CSS): the legend names the passes only, with
      // no placeholder where a pass has no value yet.
      // A pass's value is its newest one at or before the point shown: the idle gap the chart
      // draws after a burst (or a pass a frame skipped) keeps the last measured ms in the legend.
      series: [{ label: 'time', value: (u, v) => (v == null ? '' : `${v.toFixed(0)} s`) }, ...names.map((n, i) => ({
        label: n, stroke: PALETTE[i % PALETTE.length], width: 1.5, spanGaps: false,
        value: (u, v, si, idx) => {
          const ys = u.data[si] ?? [];
          let k = idx ?? ys.length - 1;
          while (k >= 0 && ys[k] == null) k--;
          return k < 0 ? '–' : `${ys[k].toFixed(1)} ms`;
        },
      }))],
    };
    this.plot = new uPlot(opts, this.series, this.chartEl);
  }

  visible() { return !this.root.hidden; }

  render(now = performance.now()) {
    if (!this.visible()) return;
    const f = this.last;
    const med = this.latencyMedian();
    const kb = (b) => (b >= 1e6 ? `${(b / 1e6).toFixed(2)} MB` : `${(b / 1e3).toFixed(1)} kB`);
    const ms = (v) => (v == null ? '–' : `${v.toFixed(1)} ms`);
    const rows = [
      ['fps', this.fps(now).toFixed(1), 'stat-fps'],
      ['latency', `${ms(this.lastLatency)} (median ${ms(med)})`, 'stat-latency'],
      ['bytes/s', `${kb(this.bytesPerSec(now))}/s`, 'stat-bps'],
      ['frame', f ? `#${f.frameId} · ${f.width}×${f.height} · ${kb(f.frameBytes)}` : '–', 'stat-frame'],
      ['server', f ? `gpu ${ms(f.gpuMs)} · render ${ms(f.renderMs)} · ${this.encodeText(f)}` : '–', 'stat-server'],
      ...Object.entries(this.extra).map(([k, v]) => [k, v, `stat-${k.replace(/\W+/g, '-')}`]),
    ];
    this.text.replaceChildren(...rows.map(([k, v, id]) => {
      const tr = document.createElement('tr');
      tr.id = id;
      const th = document.createElement('th');
      th.textContent = k;
      const td = document.createElement('td');
      td.textContent = v;
      tr.append(th, td);
      return tr;
    }));
  }

  /**
   * The header's encode ms. A JPEG the GPU encoded took its time inside the frame's GPU ms and
   * arrives with (nearly) none here: say where it went rather than show 0.0.
   */
  encodeText(f) {
    if (this.gpuJpeg && f.format === 'jpeg' && f.frameEncodeMs < 0.05) return 'encode on the GPU (in gpu ms)';
    return `encode ${f.frameEncodeMs.toFixed(1)} ms`;
  }

  /** Re-fits the chart after the overlay was shown (uPlot does not draw while hidden). */
  shown() {
    if (this.plot && this.series) this.redraw();
  }
}
