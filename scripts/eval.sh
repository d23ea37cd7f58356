#!/usr/bin/env bash
# `npm run eval -- …`: the fidelity report. Installs and builds what is missing
# (the engine and the page into dist/ when dist/ is absent or older than its sources), then runs
# scripts/eval.mjs with the arguments. Build output goes to stderr; see --help for usage.
set -euo pipefail
cd "$(dirname "$0")/.."

for a in "$@"; do
  case "$a" in --help|-h) exec node scripts/eval.mjs "$@" ;; esac
done

# Refuse bad arguments at once, before installing or building anything.
node scripts/eval.mjs --parse-only "$@"

bash scripts/setup.sh browser >&2

bash scripts/build-if-stale.sh eval
exec node scripts/eval.mjs "$@"
