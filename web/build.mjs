// Build web/dist/: the page's modules (src/*) and the WebAssembly core made by wasm-bindgen
// (pkg/vibrobot_web.js + pkg/vibrobot_web_bg.wasm, written by scripts/web.sh). Plain ES
// modules, no bundler: the files are copied as they are. Prints the size of dist (bytes, and
// gzip via node's zlib), with and without the wasm.
import { cpSync, existsSync, mkdirSync, readdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { gzipSync } from 'node:zlib';

const here = dirname(fileURLToPath(import.meta.url));
const src = join(here, 'src');
const pkg = join(here, 'pkg');
const dist = join(here, 'dist');
const core = ['vibrobot_web.js', 'vibrobot_web_bg.wasm'];

for (const f of core) {
  if (!existsSync(join(pkg, f))) {
    console.error(`build: ${join('pkg', f)} is missing: run scripts/web.sh (it compiles the core first)`);
    process.exit(1);
  }
}

rmSync(dist, { recursive: true, force: true });
mkdirSync(dist, { recursive: true });
cpSync(src, dist, { recursive: true });
for (const f of core) cpSync(join(pkg, f), join(dist, f));

/** Every file under `dir`, as paths relative to it. */
function files(dir, prefix = '') {
  return readdirSync(dir).flatMap((name) => {
    const p = join(dir, name);
    return statSync(p).isDirectory() ? files(p, join(prefix, name)) : [join(prefix, name)];
  });
}

let raw = 0, gz = 0, rawNoWasm = 0, gzNoWasm = 0;
for (const f of files(dist)) {
  const bytes = readFileSync(join(dist, f));
  const z = gzipSync(bytes, { level: 9 }).length;
  raw += bytes.length;
  gz += z;
  if (!f.endsWith('.wasm')) {
    rawNoWasm += bytes.length;
    gzNoWasm += z;
  }
}
const kb = (n) => `${(n / 1024).toFixed(1)} KiB`;
console.log(`dist: ${raw} bytes (${kb(raw)}), gzip ${gz} bytes (${kb(gz)})`);
console.log(`dist without the wasm: ${rawNoWasm} bytes (${kb(rawNoWasm)}), gzip ${gzNoWasm} bytes (${kb(gzNoWasm)})`);
