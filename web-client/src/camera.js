// Orbit camera: yaw/pitch/distance around a target, in the server's world (y up).
// The client owns the camera and sends eye/target/up; the server only renders it.

const DEFAULT = { eye: [2.2, 1.3, 2.6], target: [0, 0.45, 0], fov_deg: 40 };
const PITCH_LIMIT = Math.PI / 2 - 0.02;

export class OrbitCamera {
  constructor(initial = DEFAULT) {
    this.setHome(initial);
    this.reset();
  }
  /** The camera `reset` returns to (the scene's framing camera from the server's hello). */
  setHome(cam) {
    this.home = {
      eye: [...(cam?.eye ?? DEFAULT.eye)],
      target: [...(cam?.target ?? DEFAULT.target)],
      fov_deg: cam?.fov_deg ?? DEFAULT.fov_deg,
    };
  }
  reset() {
    const [ex, ey, ez] = this.home.eye;
    const [tx, ty, tz] = this.home.target;
    const d = [ex - tx, ey - ty, ez - tz];
    this.distance = Math.hypot(...d) || 1;
    this.yaw = Math.atan2(d[0], d[2]);
    this.pitch = Math.asin(Math.max(-1, Math.min(1, d[1] / this.distance)));
    this.target = [tx, ty, tz];
    this.fov = this.home.fov_deg;
  }
  /** Radians of rotation. */
  orbit(dYaw, dPitch) {
    this.yaw += dYaw;
    this.pitch = Math.max(-PITCH_LIMIT, Math.min(PITCH_LIMIT, this.pitch + dPitch));
  }
  /** Moves the target in the view plane; dx, dy in fractions of the view height. */
  pan(dx, dy) {
    const { right, up } = this.basis();
    const s = this.distance * 2 * Math.tan((this.fov * Math.PI) / 360);
    for (let i = 0; i < 3; i++) this.target[i] += (-dx * right[i] + dy * up[i]) * s;
  }
  /** factor > 1 moves away. */
  zoom(factor) {
    this.distance = Math.max(0.05, Math.min(500, this.distance * factor));
  }
  eye() {
    const cp = Math.cos(this.pitch);
    return [
      this.target[0] + this.distance * cp * Math.sin(this.yaw),
      this.target[1] + this.distance * Math.sin(this.pitch),
      this.target[2] + this.distance * cp * Math.cos(this.yaw),
    ];
  }
  basis() {
    const e = this.eye();
    const f = norm(sub(this.target, e));
    const right = norm(cross(f, [0, 1, 0]));
    const up = cross(right, f);
    return { forward: f, right, up };
  }
  /** The `camera` object of a FrameDesc. */
  toDesc() {
    const r = (v) => v.map((x) => Math.round(x * 1e5) / 1e5);
    return { eye: r(this.eye()), target: r(this.target), up: [0, 1, 0], fov_deg: this.fov };
  }
}

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => {
  const l = Math.hypot(...a) || 1;
  return [a[0] / l, a[1] / l, a[2] / l];
};
