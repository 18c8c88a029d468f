#!/usr/bin/env bash
# Build the browser app into web/dist/: the core compiled to WebAssembly (crates/vibrobot-web),
# its JavaScript bindings made by the `wasm-bindgen` tool of the crate's exact version, and the
# page's modules. Installs what it needs: the wasm32 target, the tool (from crates.io, once),
# and the page's npm packages (web/package-lock.json). Serve the result with `vibrobot serve`.
set -euo pipefail
cd "$(dirname "$0")/.."

rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown
# The tool must be the version the crate links against (Cargo.lock), or it refuses the module.
want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [[ "$have" != "$want" ]]; then
    echo "web: installing wasm-bindgen-cli $want (once)"
    cargo install --quiet wasm-bindgen-cli --version "=$want"
fi

cargo build --release -p vibrobot-web --target wasm32-unknown-unknown
rm -rf web/pkg
wasm-bindgen --target web --no-typescript --out-dir web/pkg \
    target/wasm32-unknown-unknown/release/vibrobot_web.wasm

cd web
npm ci --no-audit --no-fund --loglevel=error
npm run --silent build
