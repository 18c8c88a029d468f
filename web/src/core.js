// The page's one door into the WebAssembly core (wasm-bindgen's `vibrobot_web.js`).
//
// Everything crosses as JSON text: the values of the form go in as `{"key": "raw text"}` (the
// core parses the text, so its messages name exactly what the person typed), reports and
// tables come back as JSON. A call that fails throws a JS Error whose message is the JSON
// object `{"field", "message"}`; `coreError` turns it into `Error(message)` with a `.field`
// (the parameter's key, or "model", "values", "grid", "run").
import init, * as wasm from './vibrobot_web.js';

/** Load and instantiate the module (once; later calls return at once). */
export async function ready() {
  await init();
}

/** The core's thrown error as `Error(message)` with `.field`; the raw text if it is not JSON. */
export function coreError(e) {
  if (e instanceof Error && typeof e.field === 'string') return e; // already converted
  const raw = e instanceof Error ? e.message : String(e);
  try {
    const parsed = JSON.parse(raw);
    if (parsed && typeof parsed.message === 'string') {
      const err = new Error(parsed.message);
      err.field = typeof parsed.field === 'string' ? parsed.field : '';
      return err;
    }
  } catch {
    // not JSON: fall through
  }
  const err = new Error(raw);
  err.field = '';
  return err;
}

/** Call `f`, rethrowing the core's error as `coreError` makes it. */
function call(f) {
  try {
    return f();
  } catch (e) {
    throw coreError(e);
  }
}

const json = (values) => (typeof values === 'string' ? values : JSON.stringify(values));

/** The robots, the default first: `[{name, summary}]`. */
export const models = () => JSON.parse(wasm.models());

/** The robot `name`'s parameter groups, columns, measurements and words. */
export const model = (name) => call(() => JSON.parse(wasm.model(name)));

/** Every error of `values` at once: `[{field, message}]` (empty: the values run). */
export const check = (name, values) => JSON.parse(wasm.check(name, json(values))).errors;

/** What the animation draws of the robot (see the core's `sketch`). */
export const sketch = (name, values) => call(() => JSON.parse(wasm.sketch(name, json(values))));

/** The scenario file text that `vibrobot simulate FILE` reads. */
export const scenarioToml = (name, values) => call(() => wasm.scenario_toml(name, json(values)));

/**
 * One run, as `vibrobot simulate` runs it: the core's `Run` (its columns, modes, report and
 * trajectory.csv). Free it with `.free()` once it is replaced.
 */
export const simulate = (name, values, record) =>
  call(() => wasm.simulate(name, json(values), record));

/** The parsed report of a `Run`. */
export const report = (run) => JSON.parse(run.report());

/** The core's `SpeedMap` of `values` over `slow` (rows) and `fast` (columns) specs. */
export const speedMap = (name, values, slow, fast) =>
  call(() => wasm.speed_map(name, json(values), slow, fast));

export { call };
