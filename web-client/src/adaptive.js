// Adaptive quality: lower resolution / JPEG quality while the user drags, full quality when still.
// Pure logic (no DOM) so the rule is easy to read and to test; README.md documents it.

export const ADAPTIVE_DEFAULTS = {
  targetFps: 20,     // what a drag should feel like; budget = 1000 / targetFps ms per frame
  minScale: 0.25,    // never below a quarter of the window's pixels per side
  settleMs: 350,     // no input for this long = still
  dragJpeg: 65,      // JPEG quality cap while dragging
  netJpeg: 40,       // ... when the network, not the renderer, is the bottleneck
  alpha: 0.3,        // EWMA weight of a new measurement
};

export class AdaptiveQuality {
  constructor(opts = {}) {
    this.o = { ...ADAPTIVE_DEFAULTS, ...opts };
    this.enabled = true;
    this.userJpeg = 85;
    this.dragScale = 1;    // learned across drags: the next drag starts where the last one ended
    this.latency = null;   // EWMA input-to-frame ms while interacting
    this.interval = null;  // EWMA frame-to-frame ms while interacting
    this.serverMs = null;  // EWMA render + encode ms (from the frame header)
    this.lastInput = -Infinity;
    this.lastChange = -Infinity;
    this.lastFrameAt = null;
    this.held = false;     // a pointer is down
  }
  get budget() { return 1000 / this.o.targetFps; }
  input(now) { this.lastInput = now; }
  interacting(now) { return this.held || now - this.lastInput < this.o.settleMs; }

  /** One complete frame arrived. latencyMs is null when it echoed no new input. */
  frame(now, latencyMs, serverMs) {
    const a = this.o.alpha;
    const ew = (old, x) => (old == null ? x : old + a * (x - old));
    if (this.interacting(now)) {
      if (latencyMs != null) this.latency = ew(this.latency, latencyMs);
      if (this.lastFrameAt != null) this.interval = ew(this.interval, Math.min(5000, now - this.lastFrameAt));
      this.serverMs = ew(this.serverMs, serverMs);
      this.adjust(now);
    }
    this.lastFrameAt = now;
  }

  /** The drag rule: scale by sqrt(budget / cost) when too slow (pixels ~ cost), grow 15% when fast. */
  adjust(now) {
    const cost = Math.max(this.latency ?? 0, this.interval ?? 0);
    if (!cost) return;
    // Let a new size show in the measurements before deciding again.
    if (now - this.lastChange < Math.max(400, 2 * cost)) return;
    let s = this.dragScale;
    if (cost > this.budget * 1.15) s *= Math.min(0.9, Math.max(0.5, Math.sqrt(this.budget / cost)));
    else if (cost < this.budget * 0.6) s *= 1.15;
    s = Math.max(this.o.minScale, Math.min(1, Math.round(s * 16) / 16));
    if (s !== this.dragScale) {
      this.dragScale = s;
      this.lastChange = now;
    }
  }

  /** What to ask the server for now: {scale, jpeg}. */
  target(now) {
    if (!this.enabled || !this.interacting(now)) return { scale: 1, jpeg: this.userJpeg, still: true };
    const netMs = (this.latency ?? 0) - (this.serverMs ?? 0);
    const netBound = this.latency != null && netMs > 0.5 * this.latency && this.latency > this.budget;
    const cap = netBound ? this.o.netJpeg : this.o.dragJpeg;
    return { scale: this.dragScale, jpeg: Math.min(this.userJpeg, cap), still: false };
  }
}
