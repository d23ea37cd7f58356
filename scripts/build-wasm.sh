#!/usr/bin/env bash
# Builds the engine to WebAssembly and writes the JS bindings into web/src/wasm-pkg/:
#   talkface.js + talkface_bg.wasm   the plain build (runs everywhere)
#   talkface_simd_bg.wasm            the same engine built with +simd128
# Both builds share one JS glue (checked below): the page picks the .wasm at run time
# (WebAssembly.validate of a tiny SIMD module) and hands it to the glue's init().
#
# `--bench`: the same, with the bench's extra exports (cargo feature `bench`, wasm/src/wasm_bench.rs),
# into .cache/wasm-pkg-bench/ for the bench page (bench/src/tf.worker.js); the page's build has none.
set -euo pipefail
cd "$(dirname "$0")/.."
out=web/src/wasm-pkg
features=()
if [ "${1:-}" = --bench ]; then
  out=.cache/wasm-pkg-bench
  features=(--features bench)
fi
tmp=target/wasm-bindgen-simd
cargo build -q -p talkface --target wasm32-unknown-unknown --release "${features[@]}"
# A separate target dir: the other RUSTFLAGS would otherwise rebuild everything each time.
RUSTFLAGS="-C target-feature=+simd128" cargo build -q -p talkface --target wasm32-unknown-unknown --release \
  --target-dir target/simd "${features[@]}"
wasm-bindgen --target web --out-dir "$out" --out-name talkface \
  target/wasm32-unknown-unknown/release/talkface.wasm
rm -rf "$tmp"
wasm-bindgen --target web --out-dir "$tmp" --out-name talkface \
  target/simd/wasm32-unknown-unknown/release/talkface.wasm
if ! cmp -s "$out/talkface.js" "$tmp/talkface.js"; then
  echo "build-wasm: the SIMD build's JS glue differs from the plain one's; one glue cannot load both" >&2
  diff "$out/talkface.js" "$tmp/talkface.js" | head -20 >&2
  exit 1
fi
# Debian's binaryen 108 breaks wasm-bindgen output; the npm build (binaryen 132) works.
opt=(--enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext --enable-mutable-globals)
node_modules/.bin/wasm-opt -O3 "${opt[@]}" "$out/talkface_bg.wasm" -o "$out/talkface_bg.wasm"
node_modules/.bin/wasm-opt -O3 "${opt[@]}" --enable-simd "$tmp/talkface_bg.wasm" -o "$out/talkface_simd_bg.wasm"
rm -rf "$tmp"
