#!/usr/bin/env bash
# Production build of the app into dist/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh
node_modules/.bin/vite build --logLevel warn
