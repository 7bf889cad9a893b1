// Camera input: mouse, touch and pen drags (one pointer orbits, or pans with the right or middle
// button or Shift; two pointers pinch-zoom and pan), the wheel, and the arrow/zoom keys. The
// gestures' own state (the pointers down, the pinch under way) lives in the CameraGestures object;
// what they drive comes in explicitly: the camera, the adaptive rule (a drag is input) and
// onChange (the camera moved). No DOM here, so node tests it.

export const ORBIT_PER_PX = 0.008; // radians per CSS pixel of drag
export const KEY_ORBIT = (5 * Math.PI) / 180;

export class CameraGestures {
  constructor({ camera, adaptive, onChange }) {
    Object.assign(this, { camera, adaptive, onChange });
    this.pointers = new Map(); // id -> {x, y, pan}
    this.pinch = null;
  }

  /** A pointer went down: {id, x, y, button, shiftKey}. False for a button that is not ours. */
  down({ id, x, y, button, shiftKey }, now) {
    if (button !== undefined && button > 2) return false;
    this.pointers.set(id, { x, y, pan: button === 2 || button === 1 || shiftKey });
    this.adaptive.held = true;
    this.adaptive.input(now);
    this.pinch = null;
    return true;
  }

  /** A pointer moved, in a view `height` CSS pixels high. */
  move({ id, x, y, shiftKey }, height) {
    const p = this.pointers.get(id);
    if (!p) return;
    const dx = x - p.x;
    const dy = y - p.y;
    const h = height || 1;
    if (this.pointers.size === 1) {
      if (p.pan || shiftKey) this.camera.pan(dx / h, dy / h);
      else this.camera.orbit(-dx * ORBIT_PER_PX, dy * ORBIT_PER_PX);
    }
    p.x = x;
    p.y = y;
    if (this.pointers.size === 2) {
      // Two fingers: pinch zooms, the midpoint pans.
      const [a, b] = [...this.pointers.values()];
      const dist = Math.hypot(a.x - b.x, a.y - b.y);
      const mid = { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
      if (this.pinch) {
        this.camera.zoom(this.pinch.dist / Math.max(1, dist));
        this.camera.pan((mid.x - this.pinch.mid.x) / h, (mid.y - this.pinch.mid.y) / h);
      }
      this.pinch = { dist, mid };
    }
    this.onChange();
  }

  up(id, now) {
    this.pointers.delete(id);
    this.pinch = null;
    this.adaptive.held = this.pointers.size > 0;
    this.adaptive.input(now);
  }

  /** A wheel step: deltaY in pixels (deltaMode 0) or lines (1). */
  wheel(deltaY, deltaMode) {
    const dy = deltaMode === 1 ? deltaY * 16 : deltaY;
    this.camera.zoom(Math.exp(dy * 0.001));
    this.onChange();
  }

  /** A key on the view: arrows orbit (pan with Shift), +/- and PageUp/PageDown zoom. False if not ours. */
  key(key, shiftKey) {
    const c = this.camera;
    const step = 0.05;
    if (key === 'ArrowLeft') shiftKey ? c.pan(-step, 0) : c.orbit(KEY_ORBIT, 0);
    else if (key === 'ArrowRight') shiftKey ? c.pan(step, 0) : c.orbit(-KEY_ORBIT, 0);
    else if (key === 'ArrowUp') shiftKey ? c.pan(0, -step) : c.orbit(0, KEY_ORBIT);
    else if (key === 'ArrowDown') shiftKey ? c.pan(0, step) : c.orbit(0, -KEY_ORBIT);
    else if (key === '+' || key === '=' || key === 'PageUp') c.zoom(1 / 1.1);
    else if (key === '-' || key === '_' || key === 'PageDown') c.zoom(1.1);
    else return false;
    this.onChange();
    return true;
  }
}
