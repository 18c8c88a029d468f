// The main thread's side of run-worker.js: one request at a time. A new run while one is in
// flight terminates the worker (the old request settles as cancelled) and starts a fresh one,
// so a slow run never blocks the next edit.
import { coreError } from './core.js';

export class Runner {
  constructor() {
    this.worker = null;
    this.pending = new Map(); // id → {resolve, reject}
    this.nextId = 1;
    this.runId = 0; // the id of the latest run request
  }

  /** Whether a run is in flight. */
  get busy() {
    return this.pending.has(this.runId);
  }

  spawn() {
    const w = new Worker(new URL('./run-worker.js', import.meta.url), { type: 'module' });
    w.onmessage = (e) => {
      const m = e.data;
      const p = this.pending.get(m.id);
      if (!p) return;
      this.pending.delete(m.id);
      if (m.type === 'error') {
        p.reject(coreError(new Error(m.message)));
      } else {
        p.resolve(m);
      }
    };
    w.onerror = (e) => {
      e.preventDefault();
      // The worker died (e.g. out of memory): fail what it held, start afresh next time.
      this.kill(`the run stopped: ${e.message || 'the worker failed'}`);
    };
    this.worker = w;
  }

  /** Terminate the worker; every pending request is rejected with `reason`. */
  kill(reason = 'cancelled') {
    if (this.worker) this.worker.terminate();
    this.worker = null;
    for (const p of this.pending.values()) {
      const err = new Error(reason);
      err.field = 'run';
      err.cancelled = reason === 'cancelled';
      p.reject(err);
    }
    this.pending.clear();
  }

  request(msg) {
    if (!this.worker) this.spawn();
    const id = this.nextId++;
    if (msg.type === 'run') this.runId = id;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage({ ...msg, id });
    });
  }

  /** Start the worker and its module now, so that the first run does not wait for them. */
  warm() {
    this.request({ type: 'init' }).catch(() => {});
  }

  /** Run `values` of `model`, recorded; resolves to the columns named, modes, report, sketch. */
  run(model, values, columns) {
    if (this.busy) this.kill(); // a newer request wins
    return this.request({ type: 'run', model, values: JSON.stringify(values), columns });
  }

  /** trajectory.csv of the last successful run. */
  async csv() {
    return (await this.request({ type: 'csv' })).text;
  }
}
