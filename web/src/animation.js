// The robot drawn to scale: one metres → pixels scale for a run (the scale bar says which),
// the ground sliding under a camera that follows the robot.
//
// The camera: the robot's world position (the platform's x2, or the middle of a pair) is held
// at the canvas's centre, so the robot stays in view however far it travels; the ground's tick
// marks, at fixed world positions, slide under it and show the motion (the start, x = 0, has a
// flag). The scale is chosen once per run so that the whole run fits: the platform with the
// body's whole stroke (from the report's smallest and largest x1 - x2), the pair with its
// spring's whole stretch, the jumper at its greatest height.
//
// What the core fixes is drawn to scale: the main spring's free length delta, the gaps of the
// stops (front_gap, rear_gap), the legs' free length and inclination, the positions. What the
// model leaves free (the body's size, the stops' own lengths, the pair's spring length, the
// heights) is chosen for the eye, in the same scale. The stops light up while the mode code's
// last part says they are engaged (`engaged`: the front one, `rear`: the rear one).
import { fit, niceStep, themeColour } from './canvas.js';
import { rowAt, valueAt } from './interp.js';

/** A zigzag spring from (x0, y) to (x1, y), `coils` teeth of half-height `amp`. */
function spring(ctx, x0, x1, y, amp, coils = 8) {
  const len = x1 - x0;
  const lead = len * 0.12;
  ctx.beginPath();
  ctx.moveTo(x0, y);
  ctx.lineTo(x0 + lead, y);
  const n = coils * 2;
  for (let k = 1; k < n; k++) {
    const x = x0 + lead + ((len - 2 * lead) * k) / n;
    ctx.lineTo(x, y + (k % 2 ? -amp : amp));
  }
  ctx.lineTo(x1 - lead, y);
  ctx.lineTo(x1, y);
  ctx.stroke();
}

/** A zigzag between two arbitrary points (a leg). */
function springTo(ctx, ax, ay, bx, by, amp, coils = 5) {
  const dx = bx - ax;
  const dy = by - ay;
  const len = Math.hypot(dx, dy) || 1;
  ctx.save();
  ctx.translate(ax, ay);
  ctx.rotate(Math.atan2(dy, dx));
  spring(ctx, 0, len, 0, amp, coils);
  ctx.restore();
}

/** An arrow from (x, y) of length `len` along x (the drive force). */
function arrow(ctx, x, y, len) {
  if (Math.abs(len) < 2) return;
  const s = Math.sign(len);
  ctx.beginPath();
  ctx.moveTo(x, y);
  ctx.lineTo(x + len, y);
  ctx.moveTo(x + len, y);
  ctx.lineTo(x + len - s * 6, y - 4);
  ctx.moveTo(x + len, y);
  ctx.lineTo(x + len - s * 6, y + 4);
  ctx.stroke();
}

/** A length for a label: mm, cm or m. */
function lengthLabel(m, size = Math.abs(m)) {
  const r = (v) => String(Number(v.toPrecision(3))).replace('-', '−');
  if (size === 0) return '0 m';
  if (size < 0.01) return `${r(m * 1000)} mm`;
  if (size < 1) return `${r(m * 100)} cm`;
  return `${r(m)} m`;
}

/** Two lengths in the unit of the larger: "−3.35 m to 0.605 m". */
function rangeLabel(lo, hi) {
  const size = Math.max(Math.abs(lo), Math.abs(hi));
  const unit = lengthLabel(size).split(' ')[1];
  return `${lengthLabel(lo, size).split(' ')[0]} ${unit} to ${lengthLabel(hi, size)}`;
}

function extent(a) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of a) {
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  return [lo, hi];
}

export class Animation {
  constructor(canvas) {
    this.canvas = canvas;
    this.run = null;
    this.time = 0;
    new ResizeObserver(() => this.draw(this.time)).observe(canvas);
  }

  /**
   * A new run: `sketch` from the core, `t` and `col(name)` its columns (null when absent),
   * `modes`/`codes` its modes, `words` the robot's words.
   */
  setRun(run) {
    const r = { ...run };
    const x1 = r.col('x1');
    const x2 = r.col('x2');
    r.x1 = x1;
    r.x2 = x2;
    r.rel = extent(x1.map((v, i) => v - x2[i]));
    r.drive = r.col('drive_force');
    r.frontDrive = r.col('front_drive');
    r.rearDrive = r.col('rear_drive');
    if (r.sketch.kind === 'jumper') {
      r.y = r.col('y');
      r.yRange = extent(r.y);
    }
    for (const d of [r.drive, r.frontDrive, r.rearDrive]) {
      if (d) {
        const [lo, hi] = extent(d);
        r.driveMax = Math.max(r.driveMax || 0, Math.abs(lo), Math.abs(hi));
      }
    }
    this.run = r;
    this.draw(this.time);
  }

  clear() {
    this.run = null;
    this.draw(0);
  }

  /** Draw the robot at time `time` (interpolated between the recorded rows). */
  draw(time) {
    this.time = time;
    const { ctx, w, h } = fit(this.canvas);
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = themeColour('--anim-bg', '#f7f9fc');
    ctx.fillRect(0, 0, w, h);
    const r = this.run;
    if (!r) return;
    const i = rowAt(r.t, time);
    const at = (col) => valueAt(r.t, col, time, i);
    const code = r.codes[r.modes[i]] || '';
    const kind = r.sketch.kind;
    if (kind === 'platform') this.drawPlatform(ctx, w, h, r, at, code);
    else if (kind === 'pair') this.drawPair(ctx, w, h, r, at, code);
    else if (kind === 'jumper') this.drawJumper(ctx, w, h, r, at, code);
    // The mode, top left.
    ctx.fillStyle = themeColour('--muted', '#667085');
    ctx.font = '12px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'top';
    ctx.fillText(`mode ${code}`, 10, 10);
    if (kind !== 'jumper') {
      // The run's whole stroke, which fixed the scale (it may leave the platform far behind).
      const [lo, hi] = r.rel;
      ctx.fillText(`x1 − x2 from ${rangeLabel(lo, hi)} in this run`, 10, 28);
    }
  }

  /** The ground at height `gy` under a camera at world x `cam` (drawn at canvas x `cx`). */
  drawGround(ctx, w, h, gy, scale, cam, cx) {
    const line = themeColour('--ground', '#5b6473');
    ctx.fillStyle = themeColour('--ground-fill', '#e9edf3');
    ctx.fillRect(0, gy, w, h - gy);
    ctx.strokeStyle = line;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(0, gy + 0.5);
    ctx.lineTo(w, gy + 0.5);
    ctx.stroke();
    // Ticks every `step` metres of the world; every fifth one is labelled.
    const step = niceStep(40 / scale, 1);
    const left = cam - cx / scale;
    const right = cam + (w - cx) / scale;
    ctx.lineWidth = 1;
    ctx.font = '10px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    ctx.fillStyle = themeColour('--muted', '#667085');
    ctx.beginPath();
    for (let k = Math.floor(left / step); k * step <= right; k++) {
      const x = Math.round(cx + (k * step - cam) * scale) + 0.5;
      const major = k % 5 === 0;
      ctx.moveTo(x, gy);
      ctx.lineTo(x - (major ? 8 : 5), gy + (major ? 10 : 6));
      if (major) ctx.fillText(`${Number((k * step).toPrecision(6))} m`, x, gy + 12);
    }
    ctx.stroke();
    // The start, world x = 0.
    const x0 = cx + (0 - cam) * scale;
    if (x0 > -20 && x0 < w + 20) {
      ctx.strokeStyle = themeColour('--accent', '#2563eb');
      ctx.fillStyle = themeColour('--accent', '#2563eb');
      ctx.beginPath();
      ctx.moveTo(x0, gy);
      ctx.lineTo(x0, gy - 22);
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(x0, gy - 22);
      ctx.lineTo(x0 + 10, gy - 18);
      ctx.lineTo(x0, gy - 14);
      ctx.fill();
    }
    this.drawScaleBar(ctx, w, h, scale);
  }

  /** A bar of a round length, top right. */
  drawScaleBar(ctx, w, h, scale) {
    const m = niceStep(110 / scale, 1);
    const px = m * scale;
    const label = lengthLabel(m);
    ctx.font = '11px system-ui, sans-serif';
    const tw = ctx.measureText(label).width;
    const x = w - 12 - tw - 6 - px;
    const y = 18;
    ctx.strokeStyle = themeColour('--fg', '#1d2430');
    ctx.fillStyle = themeColour('--fg', '#1d2430');
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x, y - 4);
    ctx.lineTo(x, y);
    ctx.lineTo(x + px, y);
    ctx.lineTo(x + px, y - 4);
    ctx.stroke();
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    ctx.fillText(label, x + px + 6, y - 1);
  }

  /**
   * The platform robot. Positions along the platform, s, from the inside of its rear wall: the
   * main spring from s = 0 to the body's rear face at s = delta + u (u = x1 - x2), the body
   * `bw` wide, the front stop's tip at s = delta + bw + front_gap (so that it touches the body
   * at u = front_gap), the rear stop's tip at s = delta - rear_gap (touching at u = -rear_gap).
   * The stops' own free lengths are chosen so that the deepest engagement of the run leaves
   * them a fifth of it.
   */
  drawPlatform(ctx, w, h, r, at, code) {
    const sk = r.sketch;
    const [umin, umax] = r.rel;
    const frontDepth = Math.max(0, umax - sk.front_gap);
    const stopLen = Math.max(0.5 * sk.delta, 1.25 * frontDepth);
    // The horizontal extent to fit, in metres, for a body width `bw`.
    const fitScale = (bw) => {
      const wall = sk.delta + bw + sk.front_gap + stopLen;
      const lo = Math.min(0, sk.delta + umin) - 0.1 * wall;
      const hi = Math.max(wall, sk.delta + umax + bw) + 0.1 * wall;
      const centre = wall / 2;
      const half = Math.max(centre - lo, hi - centre);
      return Math.min((w * 0.46) / half, (h * 0.32) / (1.2 * bw + 1e-12));
    };
    let scale = fitScale(0.7 * sk.delta);
    const bw = Math.max(0.7 * sk.delta, 26 / scale);
    scale = fitScale(bw);
    const bh = Math.min(bw * 0.8, h * 0.25 / scale);
    const wallS = sk.delta + bw + sk.front_gap + stopLen; // the front wall's inside
    const ph = bh * 2.0; // the platform's inner height
    const wallT = Math.max(3 / scale, 0.04 * wallS); // wall thickness
    const x2 = at(r.x2);
    const u = at(r.x1) - x2;
    const cam = x2 + wallS / 2; // the camera follows the platform's middle
    const cx = w / 2;
    const gy = Math.round(h * 0.72);
    const X = (s) => cx + (x2 + s - cam) * scale; // a position along the platform → canvas x
    this.drawGround(ctx, w, h, gy, scale, cam, cx);

    const skid = 4;
    const floorY = gy - skid - wallT * scale; // the platform floor's top
    const topY = floorY - ph * scale;
    const bodyTop = floorY - bh * scale;
    const bodyMid = (floorY + bodyTop) / 2;
    const frame = themeColour('--platform', '#3b4a63');
    const frameFill = themeColour('--platform-fill', '#dfe6f0');
    const lit = themeColour('--engaged', '#ea580c');
    const steel = themeColour('--spring', '#475467');
    // The platform: floor, rear and front walls, a roof; skids on the ground.
    ctx.fillStyle = frameFill;
    ctx.strokeStyle = frame;
    ctx.lineWidth = 1.5;
    const xl = X(-wallT);
    const xr = X(wallS + wallT);
    ctx.fillRect(xl, topY - wallT * scale, xr - xl, floorY + wallT * scale - topY + wallT * scale);
    ctx.fillStyle = themeColour('--platform-inside', '#f4f7fb');
    ctx.fillRect(X(0), topY, X(wallS) - X(0), floorY - topY);
    ctx.strokeRect(xl, topY - wallT * scale, xr - xl, floorY + wallT * scale - topY + wallT * scale);
    ctx.strokeRect(X(0), topY, X(wallS) - X(0), floorY - topY);
    ctx.fillStyle = frame;
    ctx.fillRect(xl + 4, gy - skid, 10, skid);
    ctx.fillRect(xr - 14, gy - skid, 10, skid);

    const frontOn = code.endsWith('/engaged');
    const rearOn = code.endsWith('/rear');
    const bodyRear = X(sk.delta + u);
    const bodyFront = X(sk.delta + u + bw);
    const plate = Math.max(3, 0.06 * bw * scale);
    // The front stop: a spring from the front wall to a plate; pushed by the body when engaged.
    const tipFree = X(sk.delta + bw + sk.front_gap);
    const tip = frontOn ? Math.max(tipFree, bodyFront) : tipFree;
    ctx.strokeStyle = frontOn ? lit : steel;
    ctx.lineWidth = frontOn ? 2 : 1.5;
    spring(ctx, tip + plate, X(wallS), bodyMid, bh * scale * 0.22, 6);
    ctx.fillStyle = frontOn ? lit : steel;
    ctx.fillRect(tip, bodyMid - bh * scale * 0.35, plate, bh * scale * 0.7);
    // The rear stop (when the robot has one), above the main spring.
    if (sk.rear_gap !== null && sk.rear_gap !== undefined) {
      const y = bodyMid - bh * scale * 0.28;
      const rtFree = X(sk.delta - sk.rear_gap);
      const rt = rearOn ? Math.min(rtFree, bodyRear) : rtFree;
      ctx.strokeStyle = rearOn ? lit : steel;
      ctx.lineWidth = rearOn ? 2 : 1.5;
      if (rt - plate > X(0)) spring(ctx, X(0), rt - plate, y, bh * scale * 0.1, 3);
      ctx.fillStyle = rearOn ? lit : steel;
      ctx.fillRect(rt - plate, y - bh * scale * 0.16, plate, bh * scale * 0.32);
    }
    // The main spring, free length delta, from the rear wall to the body.
    ctx.strokeStyle = steel;
    ctx.lineWidth = 1.5;
    spring(ctx, X(0), bodyRear, bodyMid + (sk.rear_gap != null ? bh * scale * 0.18 : 0), bh * scale * 0.16, 9);
    // The body.
    ctx.fillStyle = themeColour('--body', '#2563eb');
    ctx.strokeStyle = themeColour('--body-edge', '#1e40af');
    ctx.lineWidth = 1.5;
    ctx.fillRect(bodyRear, bodyTop, bodyFront - bodyRear, bh * scale);
    ctx.strokeRect(bodyRear, bodyTop, bodyFront - bodyRear, bh * scale);
    // The drive force on the body, as an arrow above it.
    if (r.drive && r.driveMax > 0) {
      ctx.strokeStyle = themeColour('--drive', '#16a34a');
      ctx.lineWidth = 2;
      const mid = (bodyRear + bodyFront) / 2;
      arrow(ctx, mid, topY - wallT * scale - 10, (at(r.drive) / r.driveMax) * Math.max(30, bw * scale));
    }
    this.legend(ctx, w, [
      [themeColour('--body', '#2563eb'), r.words.body],
      [frameFill, r.words.platform, frame],
      [lit, 'stop engaged'],
    ]);
  }

  /**
   * Two bodies on the ground joined by the main spring: the rear one at x2, the front one at
   * x1 (displacements from rest). The spring's rest length is not a parameter: it is drawn
   * four times the run's largest stretch (at least 2 cm), so that its motion shows.
   */
  drawPair(ctx, w, h, r, at) {
    const [dmin, dmax] = r.rel;
    const gap = Math.max(0.02, 4 * Math.max(Math.abs(dmin), Math.abs(dmax)));
    const bw = gap * 0.7;
    const total = 2 * bw + gap;
    const scale = Math.min((w * 0.5) / total, (h * 0.4) / bw);
    const bh = bw * 0.75;
    const x1 = at(r.x1);
    const x2 = at(r.x2);
    const cam = (x1 + x2) / 2 + total / 2; // follow the pair's middle
    const cx = w / 2;
    const gy = Math.round(h * 0.72);
    const X = (x) => cx + (x - cam) * scale;
    this.drawGround(ctx, w, h, gy, scale, cam, cx);
    const rear0 = x2; // rear body's rear face at rest: 0
    const front0 = x1 + bw + gap; // front body's rear face at rest: bw + gap
    const y = gy - bh * scale;
    ctx.strokeStyle = themeColour('--spring', '#475467');
    ctx.lineWidth = 1.5;
    spring(ctx, X(rear0 + bw), X(front0), gy - bh * scale * 0.5, bh * scale * 0.2, 9);
    const block = (x, fill, edge) => {
      ctx.fillStyle = fill;
      ctx.strokeStyle = edge;
      ctx.fillRect(X(x), y, bw * scale, bh * scale);
      ctx.strokeRect(X(x), y, bw * scale, bh * scale);
    };
    block(rear0, themeColour('--platform-fill', '#dfe6f0'), themeColour('--platform', '#3b4a63'));
    block(front0, themeColour('--body', '#2563eb'), themeColour('--body-edge', '#1e40af'));
    ctx.strokeStyle = themeColour('--drive', '#16a34a');
    ctx.lineWidth = 2;
    if (r.frontDrive && r.driveMax > 0) arrow(ctx, X(front0 + bw / 2), y - 10, (at(r.frontDrive) / r.driveMax) * bw * scale);
    if (r.rearDrive && r.driveMax > 0) arrow(ctx, X(rear0 + bw / 2), y - 10, (at(r.rearDrive) / r.driveMax) * bw * scale);
    this.legend(ctx, w, [
      [themeColour('--body', '#2563eb'), r.words.body],
      [themeColour('--platform-fill', '#dfe6f0'), r.words.platform, themeColour('--platform', '#3b4a63')],
    ]);
  }

  /**
   * The jumper: the body with its legs' attachment at height y above the ground (the column
   * y), two parallel legs inclined at phi down to the feet: at x1 on the ground in stance; in
   * flight the legs hang at their free length (x1 is then where the foot would touch down, and
   * the foot is y - leg*sin(phi) above the ground).
   */
  drawJumper(ctx, w, h, r, at, code) {
    const sk = r.sketch;
    const leg = sk.leg;
    const phi = sk.phi;
    const bw = leg * 0.9;
    const bh = leg * 0.4;
    const across = leg * Math.abs(Math.cos(phi)) + bw * 1.6;
    const up = Math.max(r.yRange[1], leg * Math.sin(phi)) + bh;
    const scale = Math.min((w * 0.5) / across, (h * 0.62) / up);
    const x2 = at(r.x2);
    const y = at(r.y);
    const x1 = at(r.x1);
    const cam = x2 - (leg * Math.cos(phi)) / 2;
    const cx = w / 2;
    const gy = Math.round(h * 0.8);
    const X = (x) => cx + (x - cam) * scale;
    const Y = (yy) => gy - yy * scale;
    this.drawGround(ctx, w, h, gy, scale, cam, cx);
    const footY = Math.max(0, y - leg * Math.sin(phi));
    const flight = code.includes('flight');
    const sliding = code.includes('slip');
    // Two parallel legs, at the body's rear and front, each a spring (its elastic element).
    ctx.strokeStyle = flight ? themeColour('--muted', '#667085') : themeColour('--spring', '#475467');
    ctx.lineWidth = 1.8;
    for (const off of [-0.3 * bw, 0.3 * bw]) {
      springTo(ctx, X(x2 + off), Y(y), X(x1 + off), Y(footY), Math.max(2, leg * scale * 0.05), 5);
      ctx.fillStyle = sliding ? themeColour('--engaged', '#ea580c') : themeColour('--fg', '#1d2430');
      ctx.beginPath();
      ctx.arc(X(x1 + off), Y(footY), 3.5, 0, 2 * Math.PI);
      ctx.fill();
    }
    // The body, its bottom at the legs' attachment.
    ctx.fillStyle = themeColour('--body', '#2563eb');
    ctx.strokeStyle = themeColour('--body-edge', '#1e40af');
    ctx.lineWidth = 1.5;
    ctx.fillRect(X(x2 - bw / 2), Y(y + bh), bw * scale, bh * scale);
    ctx.strokeRect(X(x2 - bw / 2), Y(y + bh), bw * scale, bh * scale);
    if (r.drive && r.driveMax > 0) {
      // The drive acts along the legs turned by phi1; drawn here by its size only, along x.
      ctx.strokeStyle = themeColour('--drive', '#16a34a');
      ctx.lineWidth = 2;
      arrow(ctx, X(x2), Y(y + bh) - 10, (at(r.drive) / r.driveMax) * bw * scale * 0.8);
    }
    this.legend(ctx, w, [
      [themeColour('--body', '#2563eb'), r.words.platform],
      [themeColour('--engaged', '#ea580c'), `${r.words.body} sliding`],
    ]);
  }

  /** Swatches in one row at the bottom right (under the ground line): `[[fill, text, edge?]]`. */
  legend(ctx, w, items) {
    const h = this.canvas.clientHeight;
    ctx.font = '12px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    const y = h - 16;
    let x = w - 10;
    for (const [fill, text, edge] of [...items].reverse()) {
      const tw = ctx.measureText(text).width;
      x -= tw;
      ctx.fillStyle = themeColour('--fg', '#1d2430');
      ctx.fillText(text, x, y);
      x -= 18;
      ctx.fillStyle = fill;
      ctx.fillRect(x, y - 6, 12, 12);
      if (edge) {
        ctx.strokeStyle = edge;
        ctx.lineWidth = 1;
        ctx.strokeRect(x + 0.5, y - 5.5, 11, 11);
      }
      x -= 16;
    }
  }
}
