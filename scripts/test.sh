#!/usr/bin/env bash
# Runs every test: the engine natively, then the app in headless Chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh browser
echo "== engine (fmt, clippy, cargo test)"
cargo fmt --all --check
cargo clippy -q --workspace --all-targets -- -D warnings
cargo clippy -q -p talkface --target wasm32-unknown-unknown -- -D warnings
if [ -d "${TALKFACE_FIXTURES:-../shared/fixtures}" ]; then cargo test -q --workspace --release -- --include-ignored; else cargo test -q --workspace --release; fi
echo "== build"
bash scripts/build-wasm.sh
# The SIMD paths the native tests cannot reach, checked in the SIMD build itself.
RUSTFLAGS="-C target-feature=+simd128" cargo build -q --release -p talkface --features selfcheck --example span_simd_check \
  --target wasm32-unknown-unknown --target-dir target/simd
node wasm/examples/span_simd_check.mjs target/simd/wasm32-unknown-unknown/release/examples/span_simd_check.wasm
bash scripts/fuzz.sh --wasm 300 # hostile inputs in the wasm build (natively: cargo test's prop_engine)
node_modules/.bin/tsc --noEmit -p web
node_modules/.bin/tsc --noEmit -p web/tsconfig.worker.json
node_modules/.bin/prettier --check web/src
node_modules/.bin/vite build --logLevel warn
echo "== browser (node --test)"
node --test --test-concurrency=1 tests/
