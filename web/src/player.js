// The time shared by the animation, the plots and the slider #time: play/pause advances it on
// requestAnimationFrame by the wall-clock time elapsed times the chosen speed (so a 1× run
// takes as long as the simulated time); the slider and the plots set it directly.

export class Player {
  /** `onTime(t)` draws everything at time t. */
  constructor({ play, speed, slider, text }, onTime) {
    Object.assign(this, { play, speed, slider, text, onTime });
    this.t0 = 0;
    this.t1 = 1;
    this.time = 0;
    this.playing = false;
    this.last = null;
    this.frame = this.frame.bind(this);
    play.addEventListener('click', () => this.toggle());
    slider.addEventListener('input', () => this.seek(Number(slider.value)));
    document.addEventListener('keydown', (e) => {
      // Space toggles play when no control that uses it has the focus.
      const tag = (e.target && e.target.tagName) || '';
      if (e.key === ' ' && !/^(INPUT|SELECT|TEXTAREA|BUTTON|CANVAS)$/.test(tag)) {
        e.preventDefault();
        this.toggle();
      }
    });
  }

  /** A new run spanning [t0, t1]: keeps the time where it still lies inside. */
  setSpan(t0, t1) {
    this.t0 = t0;
    this.t1 = t1 > t0 ? t1 : t0 + 1;
    this.slider.min = String(this.t0);
    this.slider.max = String(this.t1);
    this.seek(Math.min(this.t1, Math.max(this.t0, this.time)));
  }

  seek(t) {
    this.time = t;
    this.slider.value = String(t);
    const label = `t = ${t.toFixed(3)} s`;
    this.text.textContent = label;
    this.slider.setAttribute('aria-valuetext', label);
    this.onTime(t);
  }

  toggle() {
    this.playing ? this.pause() : this.start();
  }

  start() {
    if (this.playing) return;
    if (this.time >= this.t1) this.seek(this.t0);
    this.playing = true;
    this.last = null;
    this.play.textContent = '❚❚ Pause';
    this.play.setAttribute('aria-pressed', 'true');
    requestAnimationFrame(this.frame);
  }

  pause() {
    this.playing = false;
    this.play.textContent = '▶ Play';
    this.play.setAttribute('aria-pressed', 'false');
  }

  frame(now) {
    if (!this.playing) return;
    if (this.last !== null) {
      // At most 100 ms of wall time per frame, so a hidden tab does not jump ahead.
      const dt = Math.min(0.1, (now - this.last) / 1000) * Number(this.speed.value);
      let t = this.time + dt;
      if (t >= this.t1) t = this.t0; // loop
      this.seek(t);
    }
    this.last = now;
    requestAnimationFrame(this.frame);
  }
}
