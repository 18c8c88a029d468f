// Small helpers shared by the hand-written canvas drawings: sizing for the screen's
// devicePixelRatio (the backing store in device pixels, the drawing in CSS pixels), "nice"
// axis ticks, and short number labels.

/**
 * Size `canvas`'s backing store to its CSS box times devicePixelRatio and return a context
 * whose units are CSS pixels, with the box's `{w, h}`.
 */
export function fit(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, canvas.clientWidth);
  const h = Math.max(1, canvas.clientHeight);
  const bw = Math.round(w * dpr);
  const bh = Math.round(h * dpr);
  if (canvas.width !== bw || canvas.height !== bh) {
    canvas.width = bw;
    canvas.height = bh;
  }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, w, h };
}

/** A round step (1, 2 or 5 × 10^k) near `span / count`. */
export function niceStep(span, count) {
  if (!(span > 0) || !Number.isFinite(span)) return 1;
  const raw = span / Math.max(1, count);
  const p = 10 ** Math.floor(Math.log10(raw));
  const f = raw / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

/** Tick values in `[lo, hi]` at a nice step, about `count` of them. */
export function ticks(lo, hi, count = 5) {
  const step = niceStep(hi - lo, count);
  const out = [];
  const first = Math.ceil(lo / step - 1e-9);
  for (let k = first; k * step <= hi + step * 1e-9 && out.length < 100; k++) {
    out.push(Math.abs(k * step) < step * 1e-9 ? 0 : k * step);
  }
  return { values: out, step };
}

/** A tick label: as few digits as the step needs (no float noise like 0.30000000000000004). */
export function tickLabel(v, step) {
  const abs = Math.abs(v);
  if (abs !== 0 && (abs >= 1e5 || abs < 1e-4)) return v.toExponential(1);
  const digits = Math.max(0, Math.min(8, -Math.floor(Math.log10(step) + 1e-9)));
  return v.toFixed(digits);
}

/** A value for people: 4 significant digits. */
export function short(v, digits = 4) {
  if (typeof v !== 'number') return String(v);
  if (!Number.isFinite(v)) return String(v);
  if (v === 0) return '0';
  const abs = Math.abs(v);
  if (abs >= 1e6 || abs < 1e-4) return v.toExponential(digits - 1);
  return String(Number(v.toPrecision(digits)));
}

/** The colours of the page's theme, read from CSS custom properties. */
export function themeColour(name, fallback) {
  const v = getComputedStyle(document.documentElement).getPropertyValue(name).trim();
  return v || fallback;
}
