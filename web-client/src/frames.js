// Presenting complete frames (all stages of one frame id, from FrameAssembler): decoded off the
// main thread, drawn together, the newest only. A frame that arrives while one is decoding
// replaces the one waiting (latest wins: a slow decode skips frames, never queues them); a frame
// the caller calls stale is dropped before it is decoded; bitmaps no longer on screen are closed.
// The presenter owns that state; what decodes, judges and draws comes in explicitly.

/** A group that will not be drawn: its video pictures (decoding anyway) are let go when done. */
export function releaseGroup(group) {
  for (const f of group.stages.values()) f.decoded?.then((b) => b?.close());
}

export class FramePresenter {
  /**
   * decode(f) -> Promise of a bitmap (null: a video unit without a picture yet); isStale(group)
   * and isNewer(group) judge a group against what is on screen; draw(group, bitmaps) draws one;
   * onError(e) hears of a decode that failed.
   */
  constructor({ decode, isStale, isNewer, draw, onError }) {
    Object.assign(this, { decode, isStale, isNewer, draw, onError });
    this.pending = null; // the newest complete group not drawn yet
    this.decoding = false;
    this.shown = null; // {group, bitmaps} on screen, kept to repaint after a resize
  }

  push(group) {
    if (this.isStale(group)) {
      releaseGroup(group);
      return;
    }
    if (this.pending) releaseGroup(this.pending);
    this.pending = group;
    if (!this.decoding) this.present();
  }

  /** Forgets the waiting group (a new connection numbers its frames afresh). */
  reset() {
    this.pending = null;
  }

  async present() {
    this.decoding = true;
    while (this.pending) {
      const group = this.pending;
      this.pending = null;
      let bitmaps;
      try {
        bitmaps = await Promise.all([...group.stages.values()].map(async (f) => [f, await this.decode(f)]));
      } catch (e) {
        this.onError(e);
        continue;
      }
      if (bitmaps.some(([, b]) => !b)) {
        // A video unit with no picture (the decoder waits for a key frame it has asked for).
        for (const [, b] of bitmaps) b?.close();
        continue;
      }
      if (this.isNewer(group)) {
        this.draw(group, bitmaps);
        if (this.shown) for (const [, b] of this.shown.bitmaps) b.close();
        this.shown = { group, bitmaps };
      } else {
        for (const [, b] of bitmaps) b.close();
      }
    }
    this.decoding = false;
  }
}
