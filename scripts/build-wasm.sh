#!/usr/bin/env bash
# Builds the engine to WebAssembly and writes the JS bindings into web/src/wasm-pkg/.
set -euo pipefail
cd "$(dirname "$0")/.."
out=web/src/wasm-pkg
cargo build -q -p talkface --target wasm32-unknown-unknown --release
wasm-bindgen --target web --out-dir "$out" --out-name talkface \
  target/wasm32-unknown-unknown/release/talkface.wasm
# Debian's binaryen 108 breaks wasm-bindgen output; the npm build (binaryen 132) works.
node_modules/.bin/wasm-opt -O3 --enable-bulk-memory --enable-nontrapping-float-to-int \
  --enable-sign-ext --enable-mutable-globals "$out/talkface_bg.wasm" -o "$out/talkface_bg.wasm"
