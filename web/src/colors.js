// The speed map's diverging colour scale, matplotlib's RdBu_r (ColorBrewer's RdBu reversed):
// dark blue for the fastest backward speed, white at 0, dark red for the fastest forward
// speed. It is symmetric: the same |speed| gets the same depth of colour on either side, so
// white always means "does not move" and the two directions compare at a glance.

// The 11 ColorBrewer stops, from -1 (blue) to +1 (red).
const STOPS = [
  [5, 48, 97], [33, 102, 172], [67, 147, 195], [146, 197, 222], [209, 229, 240],
  [247, 247, 247],
  [253, 219, 199], [244, 165, 130], [214, 96, 77], [178, 24, 43], [103, 0, 31],
];

/** The colour `[r, g, b]` of `v` on the scale from `-limit` to `+limit` (clamped). */
export function diverging(v, limit) {
  const s = limit > 0 ? Math.max(-1, Math.min(1, v / limit)) : 0;
  const pos = ((s + 1) / 2) * (STOPS.length - 1); // 0 … 10
  const k = Math.min(STOPS.length - 2, Math.floor(pos));
  const f = pos - k;
  const a = STOPS[k];
  const b = STOPS[k + 1];
  return [0, 1, 2].map((j) => Math.round(a[j] + f * (b[j] - a[j])));
}

/** The same as a CSS colour. */
export const divergingCss = (v, limit) => `rgb(${diverging(v, limit).join(',')})`;

/** The grey of a failed point. */
export const FAILED = [150, 150, 150];
