#!/usr/bin/env bash
# Runs every test: the engine natively, then the app in headless Chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh browser
echo "== engine (cargo test)"
cargo test -q --workspace --release
echo "== build"
bash scripts/build-wasm.sh
node_modules/.bin/tsc --noEmit -p web
node_modules/.bin/vite build --logLevel warn
echo "== browser (node --test)"
node --test --test-concurrency=1 tests/
