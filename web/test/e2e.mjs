// End-to-end test of the browser app: the built page (web/dist, from `bash scripts/web.sh`)
// served by `vibrobot serve`, driven in headless Chromium, every number and file compared
// with the command line's own.
//
//   cd web && npm test      (after `bash scripts/web.sh` and `cargo build --release -p vibrobot-cli`)
//
// Environment: VIBROBOT_CLI (default ../target/release/vibrobot), CHROMIUM (default
// /usr/bin/chromium), OUT_DIR (screenshots; default web/test-output).
import { spawn, execFileSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { gzipSync } from 'node:zlib';
import { chromium } from 'playwright-core';

const WEB = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const CLI = resolve(WEB, process.env.VIBROBOT_CLI || '../target/release/vibrobot');
const DIST = join(WEB, 'dist');
const OUT = resolve(WEB, process.env.OUT_DIR || 'test-output');
const TMP = mkdtempSync(join(tmpdir(), 'vibrobot-e2e-'));
const TIMEOUT = 20_000;
const notes = [];

const passed = [];
const measured = [];
let server = null;
let browser = null;

function pass(what) {
  passed.push(what);
  console.log(`ok ${passed.length} - ${what}`);
}

class Failure extends Error {}
function assert(cond, message) {
  if (!cond) throw new Failure(message);
}

/** Run the command line; its stdout. */
function cli(args) {
  return execFileSync(CLI, args, { encoding: 'utf8', cwd: TMP, stdio: ['ignore', 'pipe', 'pipe'] });
}
const cliReport = (args) => JSON.parse(cli(['simulate', ...args, '--json']));
/** The command line's stderr of a refused call. */
function cliError(args) {
  try {
    cli(args);
  } catch (e) {
    return String(e.stderr);
  }
  throw new Failure(`vibrobot ${args.join(' ')} was expected to fail`);
}

/** Start `vibrobot serve --port 0` and read its address from the first line it prints. */
function serve() {
  return new Promise((ok, fail) => {
    const child = spawn(CLI, ['serve', '--port', '0', '--dir', DIST], { stdio: ['ignore', 'pipe', 'pipe'] });
    server = child;
    let out = '';
    let err = '';
    const timer = setTimeout(() => fail(new Failure(`vibrobot serve printed no address in 10 s: ${out}${err}`)), 10_000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = /^serving .* at (http:\/\/[^\s]+:(\d+)\/)\s*$/m.exec(out);
      if (m) {
        clearTimeout(timer);
        ok(m[1].replace(/\/$/, ''));
      }
    });
    child.stderr.on('data', (d) => { err += d; });
    child.on('error', (e) => { clearTimeout(timer); fail(new Failure(`cannot start ${CLI}: ${e.message}`)); });
    child.on('exit', (code) => { clearTimeout(timer); fail(new Failure(`vibrobot serve exited (${code}): ${err}`)); });
  });
}

function stopServer() {
  if (server && server.exitCode === null) server.kill('SIGTERM');
  server = null;
}
process.on('exit', stopServer);

function distSize() {
  let raw = 0, gz = 0, wasm = 0, wasmGz = 0;
  const walk = (d) => {
    for (const n of readdirSync(d)) {
      const p = join(d, n);
      if (statSync(p).isDirectory()) { walk(p); continue; }
      const b = readFileSync(p);
      if (n.endsWith('.wasm')) { wasm += b.length; wasmGz += gzipSync(b, { level: 9 }).length; } else { raw += b.length; gz += gzipSync(b, { level: 9 }).length; }
    }
  };
  walk(DIST);
  return { raw, gz, wasm, wasmGz };
}

async function main() {
  mkdirSync(OUT, { recursive: true });
  const base = await serve();
  console.log(`# serving at ${base}`);
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    headless: true,
  });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  const page = await context.newPage();
  page.setDefaultTimeout(TIMEOUT);
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('worker', (w) => w.on('console', (m) => { if (m.type() === 'error') problems.push(`worker console error: ${m.text()}`); }));
  const clean = (where) => assert(problems.length === 0, `${where}: ${problems.join('\n')}`);

  const status = () => page.$eval('#status', (e) => ({ state: e.dataset.state, run: Number(e.dataset.run || 0), text: e.textContent }));
  const meanSpeed = async () => Number(await page.textContent('#mean-speed'));
  /** Wait for a run newer than `after` to finish, ok. */
  async function nextRun(after) {
    await page.waitForFunction((n) => {
      const s = document.querySelector('#status');
      return s.dataset.state === 'ok' && Number(s.dataset.run || 0) > n;
    }, after);
    return status();
  }
  /** Type `value` into parameter `key` as a person would (input and change events). */
  async function setParam(key, value) {
    await page.fill(`#param-${key}`, String(value));
    await page.dispatchEvent(`#param-${key}`, 'input');
    await page.dispatchEvent(`#param-${key}`, 'change');
  }
  async function download(id, name) {
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`#${id}`)]);
    assert(dl.suggestedFilename() === name, `#${id} saved ${dl.suggestedFilename()}, expected ${name}`);
    const path = join(TMP, `page-${name}`);
    await dl.saveAs(path);
    return readFileSync(path);
  }
  async function setMap(x, y) {
    for (const [a, v] of [['x', x], ['y', y]]) {
      await page.selectOption(`#map-${a}-key`, v.key);
      await page.fill(`#map-${a}-start`, String(v.start));
      await page.fill(`#map-${a}-stop`, String(v.stop));
      await page.fill(`#map-${a}-count`, String(v.count));
    }
  }
  const shot = (name) => page.screenshot({ path: join(OUT, name), fullPage: false });

  // 1. The base case runs on load, without a click.
  await page.goto(`${base}/`);
  await page.waitForSelector('#status[data-state=ok]');
  const first = await status();
  const baseCli = cliReport([]);
  const baseSpeed = await meanSpeed();
  assert(baseSpeed === baseCli.mean_speed, `base case: page ${baseSpeed}, CLI ${baseCli.mean_speed}`);
  const firstMs = Number(await page.$eval('#status', (e) => e.dataset.ms));
  measured.push(`base case on load, compute + draw (#status): ${firstMs} ms — "${first.text}"`);
  // Every report key is in the measurements table.
  for (const key of Object.keys(baseCli)) {
    const text = await page.textContent(`#${key.replace(/_/g, '-')}`);
    assert(text === String(baseCli[key]), `measurement ${key}: page "${text}", CLI ${baseCli[key]}`);
  }
  assert((await page.inputValue('#model')) === 'paper', 'the default robot is paper');
  await page.fill('#time', '2.5');
  await page.dispatchEvent('#time', 'input');
  assert((await page.textContent('#time-text')).includes('2.500'), 'the time slider shows its time');
  await page.waitForTimeout(100);
  await shot('base-case.png');
  clean('base case');
  pass(`base case on load: #mean-speed ${baseSpeed} === CLI mean_speed, every report key shown`);

  // Plots: a click sets the time; the wheel zooms all plots together; a double-click resets.
  await page.locator('#plot-position').scrollIntoViewIfNeeded();
  const box = await page.locator('#plot-position').boundingBox();
  await page.mouse.click(box.x + 66 + (box.width - 80) * 0.25, box.y + box.height / 2);
  const clicked = Number(await page.inputValue('#time'));
  assert(Math.abs(clicked - 1.25) < 0.1, `a click at a quarter of the plot set t = ${clicked}`);
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.wheel(0, -400);
  await page.waitForTimeout(100);
  const views = await page.$$eval('canvas.plot', (cs) => cs.map((c) => c.dataset.view));
  assert(views.every((v) => v === views[0]) && views[0] !== '0:5', `zoom shared by all plots: ${views}`);
  await page.dblclick('#plot-speed');
  await page.waitForTimeout(50);
  const reset = await page.$$eval('canvas.plot', (cs) => cs.map((c) => c.dataset.view));
  assert(reset.every((v) => v === '0:5'), `a double-click resets the range: ${reset}`);
  clean('plots');
  pass('plots: a click sets the time, the wheel zooms all three together, a double-click resets');

  // 2. omega = 40.
  await setParam('omega', 40);
  const s40 = await nextRun(first.run);
  const cli40 = cliReport(['--set', 'omega=40']);
  const speed40 = await meanSpeed();
  assert(speed40 === cli40.mean_speed, `omega=40: page ${speed40}, CLI ${cli40.mean_speed}`);
  assert(speed40 !== baseSpeed, 'omega=40 changed the mean speed');
  assert(new URL(page.url()).searchParams.get('omega') === '40', `the address has omega=40: ${page.url()}`);
  clean('omega=40');
  pass(`omega=40: #mean-speed ${speed40} === CLI, differs from the base case; the address follows`);

  // 3. Invalid values: the core's messages next to their fields.
  await setParam('F', '-5');
  await setParam('m', 'abc');
  await page.waitForSelector('#status[data-state=error]');
  await page.waitForFunction(() => document.querySelector('#error-m').textContent.length > 0);
  const errF = await page.textContent('#error-F');
  const errM = await page.textContent('#error-m');
  const cliF = cliError(['simulate', '--set', 'F=-5', '--json']);
  assert(errF.length > 0 && cliF.includes(errF), `#error-F "${errF}" is the CLI's message: ${cliF}`);
  assert(errM.length > 0 && errM.includes('`m`'), `#error-m names m: "${errM}"`);
  assert((await page.getAttribute('#param-F', 'aria-invalid')) === 'true', 'F is marked aria-invalid');
  await page.evaluate(() => window.scrollTo(0, 0));
  await shot('invalid-field.png');
  await setParam('F', await page.getAttribute('#param-F', 'data-default'));
  await setParam('m', await page.getAttribute('#param-m', 'data-default'));
  const restored = await nextRun(s40.run);
  assert((await meanSpeed()) === speed40, 'restored values run again');
  assert((await page.textContent('#error-F')) === '' && (await page.textContent('#error-m')) === '', 'the messages are gone');
  clean('invalid values');
  pass(`invalid values: #error-F "${errF}" (the CLI's text), #error-m "${errM}"; restored`);

  // 4. Downloads: trajectory.csv byte for byte, scenario.toml runs to the same speed.
  const traj = await download('download-trajectory', 'trajectory.csv');
  const outDir = join(TMP, 'sim40');
  cli(['simulate', '--set', 'omega=40', '--out', outDir]);
  const cliTraj = readFileSync(join(outDir, 'trajectory.csv'));
  assert(traj.equals(cliTraj), `trajectory.csv differs from the CLI's (${traj.length} vs ${cliTraj.length} bytes)`);
  const toml = await download('download-scenario', 'scenario.toml');
  const tomlPath = join(TMP, 'scenario.toml');
  writeFileSync(tomlPath, toml);
  const fromToml = JSON.parse(cli(['simulate', tomlPath, '--json']));
  assert(fromToml.mean_speed === speed40, `scenario.toml runs to ${fromToml.mean_speed}, the page ${speed40}`);
  clean('downloads');
  pass(`downloads: trajectory.csv (${traj.length} bytes) byte for byte; scenario.toml runs to the same mean speed`);

  // 5. A small map, to completion, byte for byte with `vibrobot sweep`.
  await setParam('t_end', 2);
  await nextRun(restored.run);
  await setMap({ key: 'omega', start: 20, stop: 50, count: 4 }, { key: 'F', start: 50, stop: 150, count: 3 });
  await page.click('#map-start');
  await page.waitForSelector('#map-progress-text[data-state=done]');
  assert((await page.textContent('#map-progress-text')).startsWith('12 / 12 points'), 'the small map finished 12 points');
  const mapCsv = await download('download-map', 'map.csv');
  const cliMap = join(TMP, 'map.csv');
  cli(['sweep', '--set', 't_end=2', '--grid', 'F=50:150:3', '--grid', 'omega=20:50:4', '--out', cliMap]);
  const cliMapBytes = readFileSync(cliMap);
  assert(mapCsv.equals(cliMapBytes), `map.csv differs from vibrobot sweep's:\n${mapCsv}\n---\n${cliMapBytes}`);
  assert((await page.textContent('#map-cli-line')).includes('--grid F=50:150:3 --grid omega=20:50:4'), 'the map shows its command line');
  // A click on a cell loads it: the top-right cell is F = 150, omega = 50.
  await page.locator('#map-canvas').scrollIntoViewIfNeeded();
  const mbox = await page.locator('#map-canvas').boundingBox();
  const before = (await status()).run;
  await page.mouse.move(mbox.x + mbox.width / 2, mbox.y + mbox.height / 2);
  await page.waitForTimeout(50);
  const hover = await page.textContent('#map-hover');
  assert(/omega = .*F = .*mean speed/.test(hover), `hover shows the cell: "${hover}"`);
  await page.mouse.click(mbox.x + 72, mbox.y + 18); // the top-left cell: omega 20, F 150
  await nextRun(before);
  assert((await page.inputValue('#param-omega')) === '20' && (await page.inputValue('#param-F')) === '150', 'a click loads the cell into the form');
  const pointSpeed = Number(mapCsv.toString().split('\n')[1 + 2 * 4 + 0].split(',')[mapCsv.toString().split('\n')[0].split(',').indexOf('mean_speed')]);
  assert((await meanSpeed()) === pointSpeed, `the loaded cell runs to the map's speed ${pointSpeed}`);
  await page.locator('#map-canvas').scrollIntoViewIfNeeded();
  await shot('map-small.png');
  clean('small map');
  pass('small map (4 × 3, t_end 2): map.csv byte for byte with vibrobot sweep; a click loads a cell and runs it');

  // A map is refused when the form's values do not run, or when an axis is wrong.
  const runsBefore = (await status()).run;
  await setParam('m', 'abc');
  await page.waitForSelector('#status[data-state=error]');
  await page.click('#map-start');
  const refused = await page.textContent('#map-error');
  assert(refused.includes('m') && (await page.textContent('#map-progress-text')).startsWith('12 / 12'), `a map of invalid values is refused: "${refused}"`);
  await setParam('m', await page.getAttribute('#param-m', 'data-default'));
  await nextRun(runsBefore);
  await page.fill('#map-x-count', '0');
  await page.click('#map-start');
  const badAxis = await page.textContent('#map-error');
  assert(badAxis.length > 0, 'an axis of 0 points is refused');
  await page.fill('#map-x-count', '4');
  clean('map refusals');
  pass(`map refused for invalid base values ("${refused.slice(0, 60)}…") and a bad axis ("${badAxis.slice(0, 60)}…")`);

  // 6. A big map, cancelled: the workers stop, what was computed is kept.
  await setParam('t_end', 5);
  await nextRun((await status()).run);
  await setMap({ key: 'omega', start: 10, stop: 60, count: 60 }, { key: 'F', start: 20, stop: 200, count: 60 });
  await page.click('#map-start');
  await page.waitForFunction(() => Number(document.querySelector('#map-progress').value) > 0);
  const mapWorkers = () => page.workers().filter((w) => w.url().includes('map-worker')).length;
  assert(mapWorkers() >= 1, 'the map runs in workers');
  await page.click('#map-cancel');
  const cancelText = await page.textContent('#map-progress-text');
  assert(/^cancelled at \d+ \/ 3600/.test(cancelText), `progress says cancelled: "${cancelText}"`);
  const atCancel = await page.$eval('#map-progress', (e) => e.value);
  await page.waitForTimeout(1500);
  const later = await page.$eval('#map-progress', (e) => e.value);
  assert(later === atCancel && (await page.textContent('#map-progress-text')) === cancelText, 'the progress no longer changes');
  assert(mapWorkers() === 0, `the map's workers are terminated (${mapWorkers()} left)`);
  assert(!(await page.isDisabled('#download-map')), 'the cancelled map keeps its points for download');
  const partial = (await download('download-map', 'map.csv')).toString().trimEnd().split('\n');
  assert(partial.length - 1 === atCancel, `the partial map.csv has the ${atCancel} finished points (${partial.length - 1})`);
  clean('cancel');
  pass(`big map (60 × 60) cancelled: "${cancelText}", no worker left, ${atCancel} points kept`);

  // 7. A 50 × 50 map, timed.
  await setMap({ key: 'omega', start: 10, stop: 60, count: 50 }, { key: 'F', start: 20, stop: 200, count: 50 });
  await page.click('#map-start');
  await page.waitForSelector('#map-progress-text[data-state=done]', { timeout: 120_000 });
  const mapMs = Number(await page.$eval('#map-progress-text', (e) => e.dataset.elapsedMs));
  const cores = await page.evaluate(() => navigator.hardwareConcurrency);
  measured.push(`50 × 50 map (t_end 5), start → done in the page: ${mapMs} ms with ${Math.min(16, cores)} workers`);
  await page.locator('#map-canvas').scrollIntoViewIfNeeded();
  await shot('map.png');
  clean('50 × 50 map');
  pass(`50 × 50 map finished in ${mapMs} ms`);

  // 8. Share: the button shows the address.
  await page.click('#share');
  await page.waitForSelector('#share-url:not([hidden])');
  assert((await page.textContent('#share-url')) === page.url(), 'the share link is the address');
  clean('share');
  pass('share: #share-url is the page address');

  // 9. A shared address.
  await page.goto(`${base}/?model=two-sided&omega=45&F=80&c2=2500`);
  await page.waitForSelector('#status[data-state=ok]');
  assert((await page.inputValue('#model')) === 'two-sided', 'the robot select says two-sided');
  for (const [k, v] of [['omega', '45'], ['F', '80'], ['c2', '2500']]) {
    assert((await page.inputValue(`#param-${k}`)) === v, `#param-${k} is ${v}`);
  }
  const sharedCli = cliReport(['--model', 'two-sided', '--set', 'omega=45', '--set', 'F=80', '--set', 'c2=2500']);
  assert((await meanSpeed()) === sharedCli.mean_speed, `shared URL: page ${await meanSpeed()}, CLI ${sharedCli.mean_speed}`);
  await page.fill('#time', '3');
  await page.dispatchEvent('#time', 'input');
  await shot('shared-url.png');
  clean('shared URL');
  pass('shared URL (two-sided, omega 45, F 80, c2 2500): form, select and #mean-speed === CLI');

  // The robot select rebuilds the form; reset goes back to the defaults; play advances time.
  let now = (await status()).run;
  await page.selectOption('#model', 'paper');
  now = (await nextRun(now)).run;
  assert(new URL(page.url()).searchParams.get('model') === 'paper' && (await page.inputValue('#param-omega')) === '30', 'the select loads paper with its defaults');
  assert((await page.$('#param-c2')) === null, 'the form has only the robot\'s own parameters');
  await setParam('omega', 33);
  now = (await nextRun(now)).run;
  await page.click('#reset');
  now = (await nextRun(now)).run;
  assert((await page.inputValue('#param-omega')) === '30' && (await meanSpeed()) === baseSpeed, 'reset to defaults runs the base case');
  await page.fill('#time', '0');
  await page.dispatchEvent('#time', 'input');
  await page.click('#play');
  await page.waitForTimeout(600);
  await page.click('#play');
  const played = Number(await page.inputValue('#time'));
  assert(played > 0 && (await page.getAttribute('#play', 'aria-pressed')) === 'false', `play advanced the time to ${played} s and paused`);
  clean('select, reset, play');
  pass(`robot select, reset to defaults, play/pause (t = ${played.toFixed(3)} s after 0.6 s at 0.1×)`);

  // 10. Unknown keys in the address: a message, no crash.
  await page.goto(`${base}/?model=paper&zz=1&omega=31`);
  await page.waitForSelector('#status[data-state=ok]');
  const note = await page.textContent('#url-message');
  assert(!(await page.isHidden('#url-message')) && note.includes('zz'), `a message names the unknown key: "${note}"`);
  assert((await meanSpeed()) === cliReport(['--set', 'omega=31']).mean_speed, 'the known keys still run');
  clean('unknown key');
  pass(`unknown key in the address: "${note.slice(0, 70)}…"`);

  // 11. Every robot's default case.
  const names = JSON.parse(cli(['models', '--json'])).map((m) => m.name);
  const options = await page.$$eval('#model option', (os) => os.map((o) => o.value));
  assert(JSON.stringify(options) === JSON.stringify(names), `the robot select lists ${options}, the CLI ${names}`);
  assert(names.length === 7, `seven robots: ${names}`);
  // Every robot's report equals the command line's bit for bit: the core takes its elementary
  // functions from one implementation on every target (vibrobot_hybrid::math).
  for (const name of names) {
    await page.goto(`${base}/?model=${name}`);
    await page.waitForSelector('#status[data-state=ok]');
    const ref = cliReport(['--model', name]);
    const got = await meanSpeed();
    assert(got === ref.mean_speed, `${name}: page ${got}, CLI ${ref.mean_speed}`);
    const tEnd = Number(await page.getAttribute('#time', 'max'));
    await page.fill('#time', String(tEnd * 0.6));
    await page.dispatchEvent('#time', 'input');
    await page.screenshot({ path: join(OUT, `model-${name}.png`), clip: { x: 0, y: 0, width: 1280, height: 480 } });
    clean(name);
  }
  pass(`all ${names.length} robots load and run; #mean-speed === CLI for every one`);

  // 12. Timing in the page: a direct call of the core, warm.
  const direct = await page.evaluate(async () => {
    const w = await import('/vibrobot_web.js');
    await w.default();
    const time = (f, n) => { f(); const t0 = performance.now(); for (let k = 0; k < n; k++) f(); return (performance.now() - t0) / n; };
    return {
      recorded: time(() => w.simulate('paper', '{}', true).free(), 20),
      unrecorded: time(() => w.simulate('paper', '{}', false).free(), 50),
    };
  });
  measured.push(`base case, direct simulate() in the page (warm): recorded ${direct.recorded.toFixed(2)} ms, unrecorded ${direct.unrecorded.toFixed(3)} ms`);
  await page.goto(`${base}/`);
  await page.waitForSelector('#status[data-state=ok]');
  await setParam('omega', 30.5);
  await nextRun(1);
  measured.push(`a second run after an edit, compute + draw (#status): ${await page.$eval('#status', (e) => e.dataset.ms)} ms`);

  // 13. A narrow screen.
  await page.setViewportSize({ width: 420, height: 900 });
  await page.goto(`${base}/`);
  await page.waitForSelector('#status[data-state=ok]');
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert(overflow <= 0, `no horizontal scrolling at 420 px (${overflow} px too wide)`);
  await page.screenshot({ path: join(OUT, 'narrow.png'), fullPage: true });
  clean('narrow');
  pass('narrow screen (420 px): no horizontal overflow');

  const size = distSize();
  measured.push(`dist without the wasm: ${size.raw} bytes (gzip ${size.gz}); wasm: ${size.wasm} bytes (gzip ${size.wasmGz})`);
}

let code = 0;
try {
  await main();
} catch (e) {
  code = 1;
  console.error(`\nFAILED: ${e instanceof Failure ? e.message : e.stack || e}`);
} finally {
  if (browser) await browser.close().catch(() => {});
  stopServer();
  rmSync(TMP, { recursive: true, force: true });
}
console.log('\n# measured');
for (const m of measured) console.log(`#   ${m}`);
for (const n of notes) console.log(`# WARNING: ${n}`);
console.log(`# screenshots in ${OUT}`);
console.log(`\n${passed.length} passed, ${code} failed`);
process.exit(code);
