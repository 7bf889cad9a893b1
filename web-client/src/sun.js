// The sun's direction as the light controls show it (azimuth and elevation in degrees) and the
// light colour as an <input type=color> value. Pure functions: main.js passes the desc's values.

/** Azimuth and elevation (degrees) of the direction light travels in, `direction` (towards -sun). */
export function sunAngles(direction) {
  const [x, y, z] = direction.map((v) => -v);
  const l = Math.hypot(x, y, z) || 1;
  return { az: (Math.atan2(x, z) * 180) / Math.PI, el: (Math.asin(y / l) * 180) / Math.PI };
}

/** The light's direction for a sun at azimuth `az`, elevation `el` (clamped to 1-90 degrees). */
export function sunDirection(az, el) {
  const a = (az * Math.PI) / 180;
  const e = (Math.max(1, Math.min(90, el)) * Math.PI) / 180;
  const r = (v) => Math.round(v * 1e4) / 1e4;
  return [r(-Math.cos(e) * Math.sin(a)), r(-Math.sin(e)), r(-Math.cos(e) * Math.cos(a))];
}

export function rgbToHex(c) {
  const h = (v) => Math.round(Math.max(0, Math.min(1, v)) * 255).toString(16).padStart(2, '0');
  return `#${h(c[0])}${h(c[1])}${h(c[2])}`;
}

export function hexToRgb(s) {
  return [1, 3, 5].map((i) => Math.round((parseInt(s.slice(i, i + 2), 16) / 255) * 1000) / 1000);
}
