// Bytes counted over a sliding window of one second, as Mbit/s: the video stream's rate in the
// stats overlay, from the units' payload sizes. No DOM here.
export class RateMeter {
  constructor(windowMs = 1000) {
    this.windowMs = windowMs;
    this.samples = []; // [time ms, bytes], oldest first
  }

  add(now, bytes) {
    this.samples.push([now, bytes]);
  }

  /** Mbit/s over the window ending at `now` (older samples are let go). */
  mbps(now) {
    while (this.samples.length && now - this.samples[0][0] > this.windowMs) this.samples.shift();
    return (this.samples.reduce((n, [, b]) => n + b, 0) * 8) / 1e6;
  }
}
