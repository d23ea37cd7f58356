#!/usr/bin/env bash
# `npm run render -- …`: the headless batch mode. Installs and builds what is missing (the engine
# and the page into dist/ when dist/ is absent or older than its sources), then runs
# scripts/render.mjs with the arguments. Build output goes to stderr; see --help for usage.
set -euo pipefail
cd "$(dirname "$0")/.."

# Asking for help needs no build.
for a in "$@"; do
  case "$a" in --help|-h) exec node scripts/render.mjs "$@" ;; esac
done

# Refuse missing or unreadable files at once, before installing or building anything.
node scripts/render.mjs --precheck "$@"

bash scripts/setup.sh >&2

bash scripts/build-if-stale.sh render
exec node scripts/render.mjs "$@"
