// The page: the form, the run, its animation, plots and measurements, the speed map, the
// share link and the downloads, wired together. The scenario lives in the form (raw text, one
// input per parameter) and in the address (?model=NAME&KEY=VALUE…): every change updates both,
// checks the values with the core (all errors at once, each next to its field) and, when they
// are valid, runs them (recorded) and redraws.
import * as core from './core.js';
import { buildForm, changedValues, formValues, resetForm, setValues, showErrors } from './form.js';
import { readQuery, writeQuery } from './url.js';
import { Animation } from './animation.js';
import { PlotGroup } from './plots.js';
import { Player } from './player.js';
import { Measurements } from './measurements.js';
import { SpeedMapView } from './map.js';
import { themeColour } from './canvas.js';
import { Runner } from './runner.js';

const $ = (id) => document.getElementById(id);
const DEBOUNCE_MS = 150;

const state = {
  model: null, // the robot's name
  desc: null, // core.model(name)
  shown: false, // whether a run's results are shown (its trajectory.csv is in the runner)
  runs: 0, // how many runs finished (data-run on #status, for tests)
  seq: 0, // the latest update's number: an older one that finishes later is dropped
  timer: null,
  handled: null, // the model and values of the latest update
};

const form = $('params');
const runner = new Runner();
const status = $('status');
const animation = new Animation($('animation'));
const plots = new PlotGroup([$('plot-displacements'), $('plot-position'), $('plot-speed')], (t) => player.seek(t));
const player = new Player({ play: $('play'), speed: $('speed'), slider: $('time'), text: $('time-text') }, (t) => {
  animation.draw(t);
  plots.setTime(t);
});
const measurements = new Measurements($('measurements').tBodies[0], $('headline'));
const map = new SpeedMapView(
  () => ({ model: state.model, values: formValues(form), changed: changedValues(form) }),
  (values) => {
    setValues(form, values);
    update();
    $('sim-title').scrollIntoView({ behavior: 'smooth', block: 'start' });
  },
);

let stopTimer = null;
function setStatus(kind, text) {
  status.dataset.state = kind;
  status.textContent = text;
  // A Stop button for a run that takes long enough to want one.
  clearTimeout(stopTimer);
  if (kind === 'running') stopTimer = setTimeout(() => { $('run-stop').hidden = false; }, 400);
  else $('run-stop').hidden = true;
}

/** Mark the shown results as those of an earlier run (the form's values changed and do not run). */
function stale(on) {
  measurements.setStale(on);
  document.body.classList.toggle('is-stale', on);
}

/** Messages about the address (unknown keys, an unknown robot), above the form. */
function notice(messages) {
  const box = $('url-message');
  box.replaceChildren(...messages.map((m) => Object.assign(document.createElement('p'), { textContent: m })));
  box.hidden = messages.length === 0;
}

/** Show the robot `name` with `values` (key → text) over its defaults, and run it. */
function loadModel(name, values = {}, messages = []) {
  const desc = core.model(name);
  state.model = name;
  state.desc = desc;
  $('model').value = name;
  $('model-summary').textContent = desc.summary;
  const keys = new Set(desc.groups.flatMap((g) => g.params.map((p) => p.key)));
  const unknown = Object.fromEntries(Object.entries(values).filter(([k]) => !keys.has(k)));
  if (Object.keys(unknown).length) {
    // The core's own message for each unknown key (it lists the robot's parameters).
    const errs = core.check(name, unknown).filter((e) => e.field in unknown);
    messages.push(`Ignored from the address: ${errs.map((e) => e.message).join('; ') || Object.keys(unknown).join(', ')}`);
  }
  notice(messages);
  buildForm(form, desc, Object.fromEntries(Object.entries(values).filter(([k]) => keys.has(k))));
  measurements.setModel(desc);
  map.setModel(desc);
  update();
}

/**
 * The form changed: the address, the checks, and a run when the values are valid. Unless
 * `force`, values the page already handled are left alone (a `change` event after the `input`
 * ones, or a blur when the Stop button is clicked, must not start the same run again).
 */
function update(force = true) {
  clearTimeout(state.timer);
  const values = formValues(form);
  const key = `${state.model}?${JSON.stringify(values)}`;
  if (!force && key === state.handled) return;
  state.handled = key;
  const seq = ++state.seq;
  writeQuery(state.model, values);
  const changed = changedValues(form);
  $('cli-line').textContent = `vibrobot simulate --model ${state.model}${Object.entries(changed).map(([k, v]) => ` --set ${k}=${v}`).join('')} --json`;
  const errors = core.check(state.model, values);
  const orphans = showErrors(form, errors);
  if (errors.length) {
    const fields = errors.map((e) => e.field).filter((f, i, a) => a.indexOf(f) === i);
    const extra = orphans.length ? ` ${orphans.map((e) => e.message).join(' ')}` : '';
    setStatus('error', `${errors.length === 1 ? 'A value does' : 'Values do'} not run: ${fields.join(', ')}.${extra}`);
    stale(true);
    $('download-scenario').disabled = true;
    $('download-trajectory').disabled = true;
    return;
  }
  setStatus('running', 'computing…');
  runNow(values, seq);
}

function scheduleUpdate() {
  clearTimeout(state.timer);
  state.timer = setTimeout(() => update(false), DEBOUNCE_MS);
}

/** Run `values`, recorded (in the run worker), and show it: animation, plots, measurements. */
async function runNow(values, seq) {
  const start = performance.now();
  const model = state.model;
  const desc = state.desc;
  const kinds = new Map(desc.columns.map((c) => [c.name, c]));
  const wanted = desc.columns.filter((c) => c.kind === 'time' || c.kind === 'value').map((c) => c.name);
  $('download-trajectory').disabled = true;
  let res;
  try {
    res = await runner.run(model, values, wanted);
  } catch (e) {
    if (seq !== state.seq) return; // a newer edit took over
    if (e.cancelled) {
      setStatus('error', 'The run was stopped.');
      stale(true);
      state.shown = false;
      return;
    }
    const err = core.coreError(e);
    const box = err.field && document.getElementById(`error-${err.field}`);
    if (box && form.contains(box)) {
      box.textContent = err.message;
      $(`param-${err.field}`).setAttribute('aria-invalid', 'true');
    }
    setStatus('error', err.field === 'run' || !box ? `The run failed: ${err.message}` : `A value does not run: ${err.field}.`);
    stale(true);
    state.shown = false;
    return;
  }
  if (seq !== state.seq) return;
  const received = performance.now();
  const report = JSON.parse(res.report);
  const col = (name) => res.cols[name] || null;
  const t = col('t');
  const events = [];
  for (let i = 0; i < res.events.length; i++) if (res.events[i]) events.push(t[i]);
  const sketch = JSON.parse(res.sketch);

  const meaning = (n) => (kinds.get(n) ? kinds.get(n).meaning : n);
  const unit = (n) => (kinds.get(n) ? kinds.get(n).unit : '');
  const cBody = themeColour('--series-1', '#d9480f');
  const cPlatform = themeColour('--series-2', '#1c64f2');
  const x1 = col('x1');
  const x2 = col('x2');
  plots.setData(t, [
    { title: 'Displacements x1, x2', unit: `x1, x2, ${unit('x1')}`,
      series: [{ label: `x1 ${meaning('x1')}`, colour: cBody, y: x1 }, { label: `x2 ${meaning('x2')}`, colour: cPlatform, y: x2 }] },
    { title: `x2 — ${meaning('x2')}`, unit: `x2, ${unit('x2')}`, series: [{ label: 'x2', colour: cPlatform, y: x2 }] },
    { title: `v2 — ${meaning('v2')}`, unit: `v2, ${unit('v2')}`, series: [{ label: 'v2', colour: themeColour('--series-3', '#0e9f6e'), y: col('v2') }] },
  ], Float64Array.from(events), `${meaning('t')} t, ${unit('t')}`);
  animation.setRun({ sketch, t, col, modes: res.modes, codes: res.codes, words: desc.words });
  player.setSpan(t[0], t[t.length - 1]);
  measurements.show(report);
  stale(false);

  state.shown = true;
  state.runs += 1;
  $('download-trajectory').disabled = false;
  $('download-scenario').disabled = false;
  const done = performance.now();
  const ms = done - start;
  status.dataset.run = String(state.runs);
  status.dataset.ms = ms.toFixed(1);
  setStatus('ok', `computed in ${ms.toFixed(1)} ms (run ${res.runMs.toFixed(1)} ms, ${t.length} rows, drawn ${(done - received).toFixed(1)} ms)`);
}

/** Save `text` as a file named `name`. */
function download(name, text, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

function wire() {
  form.addEventListener('input', scheduleUpdate);
  form.addEventListener('change', scheduleUpdate);
  form.addEventListener('submit', (e) => { e.preventDefault(); update(); });
  $('model').addEventListener('change', () => loadModel($('model').value));
  $('run-stop').addEventListener('click', () => runner.kill());
  $('reset').addEventListener('click', () => { resetForm(form); update(); });
  $('share').addEventListener('click', async () => {
    const url = writeQuery(state.model, formValues(form));
    const link = $('share-url');
    link.href = url;
    link.textContent = url;
    link.hidden = false;
    try {
      await navigator.clipboard.writeText(url);
      $('share').textContent = 'Link copied';
    } catch {
      $('share').textContent = 'Copy the link';
    }
    setTimeout(() => { $('share').textContent = 'Share link'; }, 2500);
  });
  $('download-trajectory').addEventListener('click', async () => {
    if (!state.shown) return;
    try {
      download('trajectory.csv', await runner.csv(), 'text/csv');
    } catch (e) {
      if (!e.cancelled) setStatus('error', `trajectory.csv: ${e.message}`);
    }
  });
  $('download-scenario').addEventListener('click', () => {
    const values = formValues(form);
    download('scenario.toml', core.scenarioToml(state.model, values), 'text/plain');
  });
  $('download-map').addEventListener('click', () => {
    const text = map.csv();
    if (text) download('map.csv', text, 'text/csv');
  });
}

async function main() {
  wire();
  runner.warm(); // the run worker loads its module while the page loads its own
  setStatus('running', 'loading the core…');
  try {
    await core.ready();
  } catch (e) {
    setStatus('error', `The core did not load: ${e.message}`);
    return;
  }
  const list = core.models();
  $('model').replaceChildren(...list.map((m) => Object.assign(document.createElement('option'), { value: m.name, textContent: m.name, title: m.summary })));
  const q = readQuery();
  const messages = [];
  let name = q.model || list[0].name;
  if (!list.some((m) => m.name === name)) {
    try {
      core.model(name);
    } catch (e) {
      messages.push(`${e.message}; showing ${list[0].name}.`);
    }
    name = list[0].name;
  }
  loadModel(name, q.values, messages);
}

main();
