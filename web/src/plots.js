// Time plots of a recorded run, hand-drawn on canvas: several plots that share one time range
// (zoom or pan one and all follow) and one time cursor (the animation's time).
//
// Each plot keeps its curves, axes and event marks in an offscreen layer that is redrawn only
// when the data, the range or the size change; moving the cursor (60 times a second while the
// animation plays) only copies that layer and draws the cursor line over it.
//
// Mouse: the wheel zooms the time axis around the pointer, a drag pans it, a double-click
// resets it, a click (a press that did not move) sets the time. Keyboard on a focused plot:
// + and - zoom, arrow keys pan, 0 resets.
import { fit, ticks, tickLabel, themeColour } from './canvas.js';
import { lowerBound, rowAt, valueAt } from './interp.js';

const MARGIN = { left: 66, right: 14, top: 30, bottom: 36 };
const DRAG_SLOP = 4; // px a press may move and still be a click

export class PlotGroup {
  /** `canvases`: the plot canvases; `onTime(t)`: a click asked for time t. */
  constructor(canvases, onTime) {
    this.plots = canvases.map((canvas) => ({ canvas, layer: document.createElement('canvas'), spec: null }));
    this.onTime = onTime;
    this.full = [0, 1];
    this.view = [0, 1];
    this.time = 0;
    this.t = null;
    for (const p of this.plots) this.listen(p);
    const ro = new ResizeObserver(() => this.redraw());
    for (const p of this.plots) ro.observe(p.canvas);
  }

  /**
   * New data: `t` the time column, `specs[i]` for plot i: `{title, unit, series: [{label,
   * colour, y}]}`, `events` the times of the mode switches, `timeLabel` the x axis's label.
   * Keeps the zoom when the time span is unchanged.
   */
  setData(t, specs, events, timeLabel) {
    const full = [t[0], t[t.length - 1] > t[0] ? t[t.length - 1] : t[0] + 1];
    const sameSpan = this.t && full[0] === this.full[0] && full[1] === this.full[1];
    this.t = t;
    this.events = events;
    this.timeLabel = timeLabel;
    this.full = full;
    if (!sameSpan) this.view = [...full];
    this.plots.forEach((p, i) => { p.spec = specs[i]; });
    this.redraw();
  }

  /** Move the cursor to time `t`. */
  setTime(t) {
    this.time = t;
    for (const p of this.plots) this.drawCursor(p);
  }

  /** Redraw everything (data, range or size changed). */
  redraw() {
    for (const p of this.plots) {
      p.canvas.dataset.view = `${this.view[0]}:${this.view[1]}`; // the shown time range (for tests)
      this.drawLayer(p);
      this.drawCursor(p);
    }
  }

  /** Set the shared time range, kept inside the run and at least a few rows wide. */
  setView(lo, hi) {
    const [a, b] = this.full;
    const minSpan = Math.max((b - a) * 1e-4, 1e-9);
    let span = Math.min(b - a, Math.max(minSpan, hi - lo));
    lo = Math.min(Math.max(lo, a), b - span);
    this.view = [lo, lo + span];
    this.redraw();
  }

  zoom(factor, centre) {
    const [lo, hi] = this.view;
    this.setView(centre - (centre - lo) * factor, centre + (hi - centre) * factor);
  }

  /** The plot area of plot `p` in CSS pixels. */
  area(p) {
    const w = p.canvas.clientWidth;
    const h = p.canvas.clientHeight;
    // A narrow plot puts its legend on a second line under the title.
    const top = MARGIN.top + (p.twoRows ? 16 : 0);
    return { x: MARGIN.left, y: top, w: Math.max(10, w - MARGIN.left - MARGIN.right), h: Math.max(10, h - top - MARGIN.bottom) };
  }

  /** Whether plot `p`'s title and legend need two lines at its width. */
  layoutHead(p, ctx) {
    ctx.font = '600 12px system-ui, sans-serif';
    const title = ctx.measureText(p.spec.title).width;
    ctx.font = '11px system-ui, sans-serif';
    const legend = p.spec.series.reduce((s, x) => s + ctx.measureText(x.label).width + 34, 0);
    p.twoRows = title + legend + 16 > p.canvas.clientWidth - MARGIN.left - MARGIN.right;
  }

  timeOfX(p, px) {
    const a = this.area(p);
    const [lo, hi] = this.view;
    return lo + ((px - a.x) / a.w) * (hi - lo);
  }

  listen(p) {
    const c = p.canvas;
    c.tabIndex = 0;
    c.addEventListener('wheel', (e) => {
      if (!this.t) return;
      e.preventDefault();
      const x = e.offsetX;
      this.zoom(Math.exp(Math.sign(e.deltaY) * Math.min(Math.abs(e.deltaY), 120) * 0.003), this.timeOfX(p, x));
    }, { passive: false });
    let press = null;
    c.addEventListener('pointerdown', (e) => {
      if (!this.t || e.button !== 0) return;
      press = { x: e.clientX, view: [...this.view], moved: false, id: e.pointerId };
      c.setPointerCapture(e.pointerId);
    });
    c.addEventListener('pointermove', (e) => {
      if (!press || e.pointerId !== press.id) return;
      const dx = e.clientX - press.x;
      if (Math.abs(dx) > DRAG_SLOP) press.moved = true;
      if (press.moved) {
        const span = press.view[1] - press.view[0];
        const shift = (-dx / this.area(p).w) * span;
        this.setView(press.view[0] + shift, press.view[1] + shift);
        c.style.cursor = 'grabbing';
      }
    });
    const release = (e) => {
      if (!press || e.pointerId !== press.id) return;
      if (!press.moved && e.type === 'pointerup') {
        const a = this.area(p);
        if (e.offsetX >= a.x && e.offsetX <= a.x + a.w) {
          const t = Math.min(this.full[1], Math.max(this.full[0], this.timeOfX(p, e.offsetX)));
          this.onTime(t);
        }
      }
      press = null;
      c.style.cursor = '';
    };
    c.addEventListener('pointerup', release);
    c.addEventListener('pointercancel', release);
    c.addEventListener('dblclick', () => this.setView(...this.full));
    c.addEventListener('keydown', (e) => {
      if (!this.t) return;
      const [lo, hi] = this.view;
      const span = hi - lo;
      const mid = (lo + hi) / 2;
      const keys = {
        '+': () => this.zoom(0.7, mid), '=': () => this.zoom(0.7, mid), '-': () => this.zoom(1 / 0.7, mid),
        ArrowLeft: () => this.setView(lo - span * 0.1, hi - span * 0.1),
        ArrowRight: () => this.setView(lo + span * 0.1, hi + span * 0.1),
        0: () => this.setView(...this.full),
      };
      if (keys[e.key]) {
        e.preventDefault();
        keys[e.key]();
      }
    });
  }

  /** Draw plot `p`'s static layer: frame, grid, ticks, curves, events, title and legend. */
  drawLayer(p) {
    const { ctx: screen, w, h } = fit(p.canvas);
    const dpr = window.devicePixelRatio || 1;
    const layer = p.layer;
    layer.width = p.canvas.width;
    layer.height = p.canvas.height;
    const ctx = layer.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const fg = themeColour('--fg', '#1d2430');
    const muted = themeColour('--muted', '#667085');
    const grid = themeColour('--grid', '#e7eaf0');
    ctx.fillStyle = themeColour('--plot-bg', '#fff');
    ctx.fillRect(0, 0, w, h);
    screen.clearRect(0, 0, w, h);
    if (!this.t || !p.spec) return;
    this.layoutHead(p, ctx);
    const a = this.area(p);
    const t = this.t;
    const [lo, hi] = this.view;
    // The rows in view, one more on each side so that the lines reach the edges.
    const i0 = Math.max(0, lowerBound(t, lo) - 1);
    const i1 = Math.min(t.length - 1, lowerBound(t, hi));
    // The y range of what is visible.
    let ymin = Infinity;
    let ymax = -Infinity;
    for (const s of p.spec.series) {
      for (let i = i0; i <= i1; i++) {
        const v = s.y[i];
        if (v < ymin) ymin = v;
        if (v > ymax) ymax = v;
      }
    }
    if (!Number.isFinite(ymin)) { ymin = -1; ymax = 1; }
    if (ymax - ymin < 1e-12 * Math.max(1, Math.abs(ymax))) {
      const d = Math.abs(ymax) * 0.1 || 1e-3;
      ymin -= d;
      ymax += d;
    }
    const pad = (ymax - ymin) * 0.06;
    ymin -= pad;
    ymax += pad;
    p.yr = [ymin, ymax];
    const X = (tt) => a.x + ((tt - lo) / (hi - lo)) * a.w;
    const Y = (v) => a.y + a.h - ((v - ymin) / (ymax - ymin)) * a.h;

    ctx.font = '11px system-ui, sans-serif';
    ctx.lineWidth = 1;
    // Grid and ticks.
    const xt = ticks(lo, hi, Math.max(2, Math.floor(a.w / 90)));
    const yt = ticks(ymin, ymax, Math.max(2, Math.floor(a.h / 40)));
    ctx.strokeStyle = grid;
    ctx.beginPath();
    for (const v of xt.values) { const x = Math.round(X(v)) + 0.5; ctx.moveTo(x, a.y); ctx.lineTo(x, a.y + a.h); }
    for (const v of yt.values) { const y = Math.round(Y(v)) + 0.5; ctx.moveTo(a.x, y); ctx.lineTo(a.x + a.w, y); }
    ctx.stroke();
    ctx.fillStyle = muted;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (const v of xt.values) ctx.fillText(tickLabel(v, xt.step), X(v), a.y + a.h + 5);
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const v of yt.values) ctx.fillText(tickLabel(v, yt.step), a.x - 6, Y(v));
    // Axis labels.
    ctx.fillStyle = muted;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    ctx.fillText(this.timeLabel, a.x + a.w / 2, h - 2);
    ctx.save();
    ctx.translate(12, a.y + a.h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText(p.spec.unit, 0, 0);
    ctx.restore();
    // The mode switches: light ticks along the top of the plot area.
    if (this.events && this.events.length) {
      ctx.strokeStyle = themeColour('--event', 'rgba(120,120,140,0.35)');
      ctx.beginPath();
      const e0 = lowerBound(this.events, lo);
      for (let k = e0; k < this.events.length && this.events[k] <= hi; k++) {
        const x = Math.round(X(this.events[k])) + 0.5;
        ctx.moveTo(x, a.y);
        ctx.lineTo(x, a.y + 5);
      }
      ctx.stroke();
    }
    // Curves, clipped to the area. With more rows than pixels, each pixel column draws the
    // first, lowest, highest and last value of its rows (what a full polyline would show).
    ctx.save();
    ctx.beginPath();
    ctx.rect(a.x, a.y, a.w, a.h);
    ctx.clip();
    ctx.lineWidth = 1;
    ctx.lineJoin = 'bevel';
    for (const s of p.spec.series) {
      ctx.strokeStyle = s.colour;
      ctx.beginPath();
      const dense = i1 - i0 > 3 * a.w;
      if (!dense) {
        for (let i = i0; i <= i1; i++) {
          if (i === i0) ctx.moveTo(X(t[i]), Y(s.y[i]));
          else ctx.lineTo(X(t[i]), Y(s.y[i]));
        }
      } else {
        let col = null;
        let first = 0, mn = 0, mx = 0, last = 0;
        let started = false;
        const flush = () => {
          if (col === null) return;
          const x = col + 0.5;
          if (!started) { ctx.moveTo(x, Y(first)); started = true; } else ctx.lineTo(x, Y(first));
          ctx.lineTo(x, Y(mn));
          ctx.lineTo(x, Y(mx));
          ctx.lineTo(x, Y(last));
        };
        for (let i = i0; i <= i1; i++) {
          const c = Math.floor(X(t[i]));
          const v = s.y[i];
          if (c !== col) {
            flush();
            col = c; first = mn = mx = last = v;
          } else {
            if (v < mn) mn = v;
            if (v > mx) mx = v;
            last = v;
          }
        }
        flush();
      }
      ctx.stroke();
    }
    ctx.restore();
    // Frame, title, legend.
    ctx.strokeStyle = themeColour('--axis', '#98a2b3');
    ctx.lineWidth = 1;
    ctx.strokeRect(a.x + 0.5, a.y + 0.5, a.w - 1, a.h - 1);
    ctx.fillStyle = fg;
    ctx.font = '600 12px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    ctx.fillText(p.spec.title, a.x, 14);
    ctx.font = '11px system-ui, sans-serif';
    let lx = a.x + a.w;
    const ly = p.twoRows ? 30 : 14;
    ctx.textAlign = 'right';
    for (const s of [...p.spec.series].reverse()) {
      const tw = ctx.measureText(s.label).width;
      ctx.fillStyle = fg;
      ctx.fillText(s.label, lx, ly);
      ctx.strokeStyle = s.colour;
      ctx.lineWidth = 2.5;
      ctx.beginPath();
      ctx.moveTo(lx - tw - 22, ly);
      ctx.lineTo(lx - tw - 6, ly);
      ctx.stroke();
      lx -= tw + 34;
    }
  }

  /** Copy plot `p`'s layer to the screen and draw the time cursor with a dot on each curve. */
  drawCursor(p) {
    const c = p.canvas;
    const ctx = c.getContext('2d');
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, c.width, c.height);
    if (p.layer.width) ctx.drawImage(p.layer, 0, 0);
    if (!this.t || !p.spec || !p.yr) return;
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const a = this.area(p);
    const [lo, hi] = this.view;
    if (this.time < lo || this.time > hi) return;
    const x = a.x + ((this.time - lo) / (hi - lo)) * a.w;
    ctx.strokeStyle = themeColour('--cursor', '#d92d20');
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(Math.round(x) + 0.5, a.y);
    ctx.lineTo(Math.round(x) + 0.5, a.y + a.h);
    ctx.stroke();
    const i = rowAt(this.t, this.time);
    const [ymin, ymax] = p.yr;
    for (const s of p.spec.series) {
      const v = valueAt(this.t, s.y, this.time, i);
      const y = a.y + a.h - ((v - ymin) / (ymax - ymin)) * a.h;
      ctx.fillStyle = s.colour;
      ctx.beginPath();
      ctx.arc(x, y, 3.5, 0, 2 * Math.PI);
      ctx.fill();
    }
  }
}
