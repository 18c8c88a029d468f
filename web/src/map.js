// The speed map: the mean speed over a grid of two parameters, the other values the form's.
// X is the fast axis (the columns), Y the slow one (the rows): the core's map takes the slow
// axis first, as `vibrobot sweep --grid Y --grid X` does, so point `index = row * nx + col`.
//
// The work queue: one Web Worker per core (navigator.hardwareConcurrency, 1 to 16), each with
// its own copy of the core and its own map built from the same (model, values, specs). The
// main thread hands out chunks of CHUNK consecutive indices, one chunk per message, and gives
// a worker its next chunk as soon as it posts the last one back: a worker that gets the slow
// points (long transients, many impacts) simply takes fewer chunks, so the work balances
// without any estimate of a point's cost. Cancel terminates the workers at once; the points
// already back are kept, drawn and downloadable.
import { fit, ticks, tickLabel, themeColour, short } from './canvas.js';
import { diverging, divergingCss, FAILED } from './colors.js';
import { coreError, speedMap, check } from './core.js';
import { el } from './form.js';

const CHUNK = 8;
const MARGIN = { left: 70, right: 112, top: 16, bottom: 46 };

/** Where a new map starts when the robot has these keys (else around the defaults). */
const PRESETS = { x: { key: 'omega', start: 10, stop: 60, count: 20 }, y: { key: 'F', start: 20, stop: 200, count: 20 } };

const $ = (id) => document.getElementById(id);

export class SpeedMapView {
  /**
   * `base()` → `{model, values, changed}` the form's scenario now; `onPick(values)` loads
   * `{key: value}` into the form and runs it.
   */
  constructor(base, onPick) {
    this.base = base;
    this.onPick = onPick;
    this.canvas = $('map-canvas');
    this.workers = [];
    this.state = 'idle';
    this.result = null; // {model, keys:[x,y], axes:{x,y}, header, n, nx, ny, points[], done}
    this.hover = null;
    this.sel = null;
    $('map-start').addEventListener('click', () => this.start());
    $('map-cancel').addEventListener('click', () => this.cancel());
    for (const id of ['map-x-start', 'map-x-stop', 'map-x-count', 'map-y-start', 'map-y-stop', 'map-y-count']) {
      $(id).addEventListener('keydown', (e) => { if (e.key === 'Enter') this.start(); });
    }
    for (const a of ['x', 'y']) {
      $(`map-${a}-key`).addEventListener('change', () => this.axisDefaults(a, $(`map-${a}-key`).value));
    }
    this.canvas.addEventListener('pointermove', (e) => this.onHover(e));
    this.canvas.addEventListener('pointerleave', () => { this.hover = null; this.showHover(null); this.draw(); });
    this.canvas.addEventListener('click', (e) => {
      const cell = this.cellAt(e.offsetX, e.offsetY);
      if (cell) this.pick(cell);
    });
    this.canvas.addEventListener('keydown', (e) => this.onKey(e));
    new ResizeObserver(() => this.draw()).observe(this.canvas);
  }

  /** The robot changed: its keys in the selects, the presets where it has them. */
  setModel(desc) {
    this.desc = desc;
    this.params = new Map();
    for (const g of desc.groups) for (const p of g.params) this.params.set(p.key, p);
    for (const a of ['x', 'y']) {
      const sel = $(`map-${a}-key`);
      sel.replaceChildren(...desc.groups.map((g) => {
        const og = el('optgroup', { label: g.title });
        og.append(...g.params.map((p) => el('option', { value: p.key, text: `${p.key} — ${p.meaning}` })));
        return og;
      }));
    }
    const keys = [...this.params.keys()];
    const drive = (desc.groups.find((g) => g.title === 'drive') || desc.groups[0]).params.map((p) => p.key);
    const xKey = this.params.has(PRESETS.x.key) ? PRESETS.x.key : drive[0] || keys[0];
    const yKey = this.params.has(PRESETS.y.key) && PRESETS.y.key !== xKey
      ? PRESETS.y.key
      : drive.find((k) => k !== xKey) || keys.find((k) => k !== xKey);
    $('map-x-key').value = xKey;
    $('map-y-key').value = yKey;
    this.axisDefaults('x', xKey);
    this.axisDefaults('y', yKey);
    if (this.state === 'running') this.cancel();
    this.result = null;
    this.setProgress(0, 0, '', 'idle');
    $('map-error').textContent = '';
    $('download-map').disabled = true;
    this.draw();
  }

  /** Fill an axis's range: the preset where the default lies in it, else 0.5× to 2× it. */
  axisDefaults(a, key) {
    const p = this.params.get(key);
    const preset = PRESETS[a].key === key ? PRESETS[a] : PRESETS[a === 'x' ? 'y' : 'x'].key === key ? PRESETS[a === 'x' ? 'y' : 'x'] : null;
    let start, stop;
    const d = Number(p.default);
    if (preset && d >= preset.start && d <= preset.stop) {
      ({ start, stop } = preset);
    } else if (d !== 0) {
      [start, stop] = d > 0 ? [d * 0.5, d * 2] : [d * 2, d * 0.5];
    } else {
      [start, stop] = [0, 1];
    }
    const round = (v) => Number(v.toPrecision(6));
    $(`map-${a}-start`).value = String(round(start));
    $(`map-${a}-stop`).value = String(round(stop));
    $(`map-${a}-count`).value = String(PRESETS[a].count);
    const unit = p.unit && p.unit !== '-' ? ` (${p.unit})` : '';
    for (const f of ['start', 'stop']) $(`map-${a}-${f}`).title = `${key}${unit}: ${p.domain}`;
  }

  /** The axis's spec as `vibrobot sweep --grid` spells it: KEY=START:STOP:COUNT. */
  spec(a) {
    const v = (f) => $(`map-${a}-${f}`).value.trim();
    return `${$(`map-${a}-key`).value}=${v('start')}:${v('stop')}:${v('count')}`;
  }

  /** The command line that writes the same map.csv. */
  cli(base, keys, slow, fast) {
    const sets = Object.entries(base.changed).filter(([k]) => !keys.includes(k)).map(([k, v]) => ` --set ${k}=${v}`).join('');
    return `vibrobot sweep --model ${base.model}${sets} --grid ${slow} --grid ${fast} --out map.csv`;
  }

  start() {
    if (this.state === 'running') return;
    const errBox = $('map-error');
    errBox.textContent = '';
    const base = this.base();
    // A map of invalid base values would fail at every point: refused before it starts.
    const errors = check(base.model, base.values);
    const keys = [$('map-x-key').value, $('map-y-key').value];
    const blocking = errors.filter((e) => !keys.includes(e.field));
    if (blocking.length) {
      errBox.textContent = `The form's values do not run (${blocking.map((e) => e.field).join(', ')}): fix them before computing a map. ${blocking[0].message}`;
      return;
    }
    // The base values without the mapped keys: the grid sets them (and an invalid text there
    // must not block a map that overrides it).
    const values = Object.fromEntries(Object.entries(base.values).filter(([k]) => !keys.includes(k)));
    const slow = this.spec('y');
    const fast = this.spec('x');
    let header, axes, n;
    try {
      const sm = speedMap(base.model, values, slow, fast);
      try {
        header = sm.header();
        axes = JSON.parse(sm.axes());
        n = sm.len();
      } finally {
        sm.free();
      }
    } catch (e) {
      const err = coreError(e);
      errBox.textContent = err.field && err.field !== 'grid' && err.field !== 'run' ? `${err.field}: ${err.message}` : err.message;
      return;
    }
    const [ya, xa] = axes;
    this.result = {
      model: base.model, keys: [xa.key, ya.key], x: xa.values, y: ya.values, header, n,
      nx: xa.values.length, ny: ya.values.length, points: new Array(n), done: 0,
      cli: this.cli(base, keys, slow, fast),
    };
    $('map-cli-line') && ($('map-cli-line').textContent = this.result.cli);
    this.sel = null;
    this.launch({ model: base.model, values: JSON.stringify(values), slow, fast }, n);
  }

  /** Start the workers and the queue for `n` points. */
  launch(job, n) {
    this.state = 'running';
    this.started = performance.now();
    $('map-start').disabled = true;
    $('map-cancel').disabled = false;
    $('download-map').disabled = true;
    this.setProgress(0, n, `0 / ${n} points`, 'running');
    const chunks = Math.ceil(n / CHUNK);
    const count = Math.min(16, Math.max(1, navigator.hardwareConcurrency || 1), chunks);
    let next = 0;
    const give = (w) => {
      if (next >= n) return;
      const start = next;
      next = Math.min(n, next + CHUNK);
      w.postMessage({ type: 'work', start, end: next });
    };
    this.workers = [];
    for (let k = 0; k < count; k++) {
      const w = new Worker(new URL('./map-worker.js', import.meta.url), { type: 'module' });
      w.onmessage = (e) => {
        if (this.state !== 'running' || !this.workers.includes(w)) return;
        const m = e.data;
        if (m.type === 'ready') {
          give(w);
        } else if (m.type === 'points') {
          give(w); // keep the worker busy while this chunk is stored and drawn
          for (const p of JSON.parse(m.json)) this.result.points[p.index] = p;
          this.result.done += m.end - m.start;
          this.progress();
        } else if (m.type === 'error') {
          this.fail(coreError(new Error(m.message)).message);
        }
      };
      w.onerror = (e) => {
        e.preventDefault();
        this.fail(`a map worker failed: ${e.message || 'unknown error'}`);
      };
      w.postMessage({ type: 'init', ...job });
      this.workers.push(w);
    }
  }

  /** Points came back: the progress, and a redraw on the next frame. */
  progress() {
    const r = this.result;
    if (r.done >= r.n) {
      const ms = performance.now() - this.started;
      this.stop('done');
      this.elapsed = ms;
      this.setProgress(r.done, r.n, `${r.done} / ${r.n} points in ${(ms / 1000).toFixed(2)} s`, 'done', ms);
    } else {
      this.setProgress(r.done, r.n, `${r.done} / ${r.n} points`, 'running');
    }
    if (!this.pending) {
      this.pending = true;
      requestAnimationFrame(() => { this.pending = false; this.draw(); });
    }
  }

  setProgress(done, n, text, state, ms) {
    const bar = $('map-progress');
    bar.max = Math.max(1, n);
    bar.value = done;
    const t = $('map-progress-text');
    t.textContent = text;
    t.dataset.state = state;
    if (ms !== undefined) t.dataset.elapsedMs = String(Math.round(ms));
    else delete t.dataset.elapsedMs;
  }

  /** Terminate the workers; `state` is what the map is now. */
  stop(state) {
    for (const w of this.workers) w.terminate();
    this.workers = [];
    this.state = state;
    $('map-start').disabled = false;
    $('map-cancel').disabled = true;
    $('download-map').disabled = !(this.result && this.result.done > 0);
  }

  cancel() {
    if (this.state !== 'running') return;
    this.stop('cancelled');
    const r = this.result;
    this.setProgress(r.done, r.n, `cancelled at ${r.done} / ${r.n} points`, 'cancelled');
    this.draw();
  }

  fail(message) {
    if (this.state !== 'running') return;
    this.stop('error');
    $('map-error').textContent = message;
    const r = this.result;
    this.setProgress(r.done, r.n, `failed at ${r.done} / ${r.n} points`, 'error');
    this.draw();
  }

  /** map.csv: the header and the finished points' lines in index order, as `vibrobot sweep --out`. */
  csv() {
    const r = this.result;
    if (!r) return null;
    let out = `${r.header}\n`;
    for (const p of r.points) if (p) out += `${p.line}\n`;
    return out;
  }

  area() {
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    const r = this.result;
    // Square-ish cells: the area shrinks to keep cells from stretching more than 3:1.
    let aw = Math.max(10, w - MARGIN.left - MARGIN.right);
    let ah = Math.max(10, h - MARGIN.top - MARGIN.bottom);
    if (r) {
      const cw = aw / r.nx;
      const ch = ah / r.ny;
      if (cw > 3 * ch) aw = 3 * ch * r.nx;
      if (ch > 3 * cw) ah = 3 * cw * r.ny;
    }
    return { x: MARGIN.left, y: MARGIN.top, w: aw, h: ah };
  }

  cellAt(px, py) {
    const r = this.result;
    if (!r) return null;
    const a = this.area();
    if (px < a.x || px >= a.x + a.w || py < a.y || py >= a.y + a.h) return null;
    const col = Math.floor(((px - a.x) / a.w) * r.nx);
    const row = r.ny - 1 - Math.floor(((py - a.y) / a.h) * r.ny);
    return { col, row, index: row * r.nx + col };
  }

  onHover(e) {
    const cell = this.cellAt(e.offsetX, e.offsetY);
    this.canvas.style.cursor = cell ? 'pointer' : '';
    if ((cell && cell.index) !== (this.hover && this.hover.index)) {
      this.hover = cell;
      this.showHover(cell);
      this.draw();
    }
  }

  unit(key) {
    const p = this.params && this.params.get(key);
    return p && p.unit && p.unit !== '-' ? ` ${p.unit}` : '';
  }

  /** The cell's values and speed under the map. */
  showHover(cell) {
    const box = $('map-hover');
    const r = this.result;
    if (!cell || !r) { box.textContent = r ? 'Click a cell to load it into the form.' : ''; return; }
    const [xk, yk] = r.keys;
    const xv = r.x[cell.col];
    const yv = r.y[cell.row];
    const p = r.points[cell.index];
    const speedUnit = this.speedUnit();
    const what = !p ? 'not computed' : p.mean_speed === null ? `failed: ${p.status}` : `mean speed ${short(p.mean_speed)}${speedUnit}`;
    box.textContent = `${xk} = ${short(xv)}${this.unit(xk)}, ${yk} = ${short(yv)}${this.unit(yk)}: ${what}`;
  }

  speedUnit() {
    const m = this.desc && this.desc.measurements.find((x) => x.name === 'mean_speed');
    return m ? ` ${m.unit}` : '';
  }

  pick(cell) {
    const r = this.result;
    this.sel = cell;
    this.draw();
    this.onPick({ [r.keys[0]]: r.x[cell.col], [r.keys[1]]: r.y[cell.row] });
  }

  onKey(e) {
    const r = this.result;
    if (!r) return;
    const c = this.sel || { col: 0, row: 0 };
    const moves = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
    if (moves[e.key]) {
      e.preventDefault();
      const col = Math.min(r.nx - 1, Math.max(0, c.col + moves[e.key][0]));
      const row = Math.min(r.ny - 1, Math.max(0, c.row + moves[e.key][1]));
      this.sel = { col, row, index: row * r.nx + col };
      this.showHover(this.sel);
      this.draw();
    } else if (e.key === 'Enter' && this.sel) {
      e.preventDefault();
      this.pick(this.sel);
    }
  }

  /** The heat map, its axes and its colour bar. */
  draw() {
    const { ctx, w, h } = fit(this.canvas);
    ctx.clearRect(0, 0, w, h);
    const r = this.result;
    const muted = themeColour('--muted', '#667085');
    const fg = themeColour('--fg', '#1d2430');
    ctx.font = '12px system-ui, sans-serif';
    if (!r) {
      ctx.fillStyle = muted;
      ctx.textAlign = 'center';
      ctx.textBaseline = 'middle';
      ctx.fillText('Choose two parameters and compute a map.', w / 2, h / 2);
      return;
    }
    const a = this.area();
    // The colour scale is symmetric around 0: its limit is the largest |speed| computed.
    let limit = 0;
    for (const p of r.points) if (p && p.mean_speed !== null) limit = Math.max(limit, Math.abs(p.mean_speed));
    // One image pixel per cell (row 0 at the bottom), scaled up without smoothing.
    const img = new ImageData(r.nx, r.ny);
    for (let row = 0; row < r.ny; row++) {
      for (let col = 0; col < r.nx; col++) {
        const p = r.points[row * r.nx + col];
        const o = ((r.ny - 1 - row) * r.nx + col) * 4;
        if (!p) continue; // transparent: not computed (the background shows)
        const [cr, cg, cb] = p.mean_speed === null ? FAILED : diverging(p.mean_speed, limit);
        img.data[o] = cr; img.data[o + 1] = cg; img.data[o + 2] = cb; img.data[o + 3] = 255;
      }
    }
    const tmp = document.createElement('canvas');
    tmp.width = r.nx;
    tmp.height = r.ny;
    tmp.getContext('2d').putImageData(img, 0, 0);
    ctx.fillStyle = themeColour('--map-empty', '#eef1f5');
    ctx.fillRect(a.x, a.y, a.w, a.h);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(tmp, a.x, a.y, a.w, a.h);
    ctx.strokeStyle = themeColour('--axis', '#98a2b3');
    ctx.lineWidth = 1;
    ctx.strokeRect(a.x - 0.5, a.y - 0.5, a.w + 1, a.h + 1);
    // Hovered and selected cells.
    const outline = (cell, colour) => {
      if (!cell) return;
      const cw = a.w / r.nx;
      const ch = a.h / r.ny;
      ctx.strokeStyle = colour;
      ctx.lineWidth = 2;
      ctx.strokeRect(a.x + cell.col * cw + 1, a.y + (r.ny - 1 - cell.row) * ch + 1, cw - 2, ch - 2);
    };
    outline(this.sel, fg);
    outline(this.hover, themeColour('--accent', '#2563eb'));
    // Axes: ticks at round values, the cells' centres at the axis values.
    const axisTicks = (vals, len, place) => {
      const lo = vals[0];
      const hi = vals[vals.length - 1];
      // Few cells: each cell's own value under it; many: round values between them.
      if (vals.length * 46 <= len && vals.length <= 12) {
        vals.forEach((v, k) => place(v, ((k + 0.5) / vals.length) * len, String(short(v, 3))));
        return;
      }
      const tk = ticks(Math.min(lo, hi), Math.max(lo, hi), Math.max(2, Math.floor(len / 90)));
      for (const v of tk.values) {
        const pos = (((v - lo) / (hi - lo)) * (vals.length - 1) + 0.5) / vals.length * len;
        place(v, pos, tickLabel(v, tk.step));
      }
    };
    ctx.fillStyle = muted;
    ctx.strokeStyle = muted;
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    axisTicks(r.x, a.w, (v, pos, label) => {
      ctx.beginPath(); ctx.moveTo(a.x + pos, a.y + a.h); ctx.lineTo(a.x + pos, a.y + a.h + 4); ctx.stroke();
      ctx.fillText(label, a.x + pos, a.y + a.h + 6);
    });
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    axisTicks(r.y, a.h, (v, pos, label) => {
      ctx.beginPath(); ctx.moveTo(a.x, a.y + a.h - pos); ctx.lineTo(a.x - 4, a.y + a.h - pos); ctx.stroke();
      ctx.fillText(label, a.x - 6, a.y + a.h - pos);
    });
    ctx.fillStyle = fg;
    ctx.font = '12px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    const label = (k) => `${k}${this.unit(k) ? `, ${this.unit(k).trim()}` : ''}`;
    ctx.fillText(label(r.keys[0]), a.x + a.w / 2, a.y + a.h + 40);
    ctx.save();
    ctx.translate(16, a.y + a.h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText(label(r.keys[1]), 0, 0);
    ctx.restore();
    // The colour bar, from -limit (bottom) to +limit (top).
    const bx = a.x + a.w + 18;
    const bw = 14;
    const steps = 64;
    for (let k = 0; k < steps; k++) {
      const v = limit * (1 - (2 * (k + 0.5)) / steps);
      ctx.fillStyle = divergingCss(v, limit);
      ctx.fillRect(bx, a.y + (k * a.h) / steps, bw, a.h / steps + 1);
    }
    ctx.strokeStyle = themeColour('--axis', '#98a2b3');
    ctx.strokeRect(bx - 0.5, a.y - 0.5, bw + 1, a.h + 1);
    ctx.fillStyle = muted;
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    if (limit > 0) {
      const tk = ticks(-limit, limit, 4);
      for (const v of tk.values) {
        const y = a.y + ((limit - v) / (2 * limit)) * a.h;
        ctx.fillText(tickLabel(v, tk.step), bx + bw + 4, y);
      }
    }
    ctx.save();
    ctx.translate(bx + bw + 62, a.y + a.h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = 'center';
    ctx.fillStyle = fg;
    ctx.fillText(`mean speed,${this.speedUnit()}`, 0, 0);
    ctx.restore();
  }
}
