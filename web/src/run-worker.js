// The page's runs, off the main thread: a run of a long simulated time can take seconds (and
// a huge one could exhaust the module's memory), so it runs here, where the page stays
// responsive and a newer request simply terminates this worker. It keeps the last run that
// succeeded, for its trajectory.csv.
import init, { simulate, sketch } from './vibrobot_web.js';

let last = null; // the core's Run of the latest success

self.onmessage = async (e) => {
  const m = e.data;
  try {
    await init();
    if (m.type === 'init') {
      self.postMessage({ type: 'ready', id: m.id });
    } else if (m.type === 'run') {
      const t0 = performance.now();
      const run = simulate(m.model, m.values, true);
      const runMs = performance.now() - t0;
      const cols = {};
      for (const name of m.columns) cols[name] = run.column(name);
      const modes = run.mode_indices();
      const events = run.events();
      const out = {
        type: 'result', id: m.id, runMs, report: run.report(), cols, modes, events,
        codes: run.mode_codes(), sketch: sketch(m.model, m.values),
      };
      if (last) last.free();
      last = run;
      const buffers = [...Object.values(cols), modes, events].map((a) => a.buffer);
      self.postMessage(out, buffers);
    } else if (m.type === 'csv') {
      if (!last) throw new Error(JSON.stringify({ field: 'run', message: 'no run to save yet' }));
      self.postMessage({ type: 'csv', id: m.id, text: last.trajectory_csv() });
    }
  } catch (err) {
    self.postMessage({ type: 'error', id: m.id, message: err instanceof Error ? err.message : String(err) });
  }
};
