#!/usr/bin/env bash
# Starts the app: installs what is missing, builds the engine, serves the page.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh
echo "talkface: open http://127.0.0.1:5173/"
exec node_modules/.bin/vite --host 127.0.0.1 --port 5173
