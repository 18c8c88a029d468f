// Reading a recorded trajectory at any time: the rows are at increasing times (a mode switch
// may repeat a time: the row before the switch and the row after it), so a binary search finds
// the last row at or before t, and the values between two rows are interpolated linearly
// (the recording is dense, 200 rows per drive period, so a straight line is what the eye
// needs). Modes are not interpolated: the row's own mode holds until the next row.

/** The index of the last row with `t[i] <= time` (0 before the first row). */
export function rowAt(t, time) {
  let lo = 0;
  let hi = t.length - 1;
  if (hi < 0 || time <= t[0]) return 0;
  if (time >= t[hi]) return hi;
  // Invariant: t[lo] <= time < t[hi].
  while (hi - lo > 1) {
    const mid = (lo + hi) >>> 1;
    if (t[mid] <= time) lo = mid;
    else hi = mid;
  }
  return lo;
}

/** The value of column `y` at `time`, linear between the two rows around it. */
export function valueAt(t, y, time, i = rowAt(t, time)) {
  if (i >= t.length - 1) return y[t.length - 1];
  const dt = t[i + 1] - t[i];
  // A repeated time (a switch row) has no width: take the row itself.
  if (!(dt > 0)) return y[i];
  const s = Math.min(1, Math.max(0, (time - t[i]) / dt));
  return y[i] + s * (y[i + 1] - y[i]);
}

/** The first index with `t[i] >= time` (t.length when none). */
export function lowerBound(t, time) {
  let lo = 0;
  let hi = t.length;
  while (lo < hi) {
    const mid = (lo + hi) >>> 1;
    if (t[mid] < time) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}
