#!/usr/bin/env bash
# `npm run bench [-- --smoke | --rounds N | --no-memory | --no-native …]`: builds what is missing
# or stale (the engine, plain and SIMD, for the page and, with the bench exports, for the bench
# page; the page into dist/; the bench page into .cache/bench-dist), then runs bench/run.mjs.
# Build output goes to stderr; the table to stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
case " $* " in *" --help "*|*" -h "*) exec node bench/run.mjs --help ;; esac

bash scripts/setup.sh browser >&2

# Is $1 missing, or any file under the other paths newer than it?
newer() {
  local ref=$1; shift
  [ -f "$ref" ] || return 0
  [ -n "$(find "$@" -type f -newer "$ref" -print -quit 2>/dev/null)" ]
}
pkg=web/src/wasm-pkg
if [ ! -f "$pkg/talkface_simd_bg.wasm" ] || newer "$pkg/talkface_simd_bg.wasm" wasm/src wasm/Cargo.toml Cargo.lock scripts/build-wasm.sh; then
  echo "[bench] building the engine (plain and SIMD)" >&2
  bash scripts/build-wasm.sh >&2
fi
bench_pkg=.cache/wasm-pkg-bench
if [ ! -f "$bench_pkg/talkface_simd_bg.wasm" ] || newer "$bench_pkg/talkface_simd_bg.wasm" wasm/src wasm/Cargo.toml Cargo.lock scripts/build-wasm.sh; then
  echo "[bench] building the bench's engine (plain and SIMD, with the bench exports)" >&2
  bash scripts/build-wasm.sh --bench >&2
fi
if newer dist/index.html web public vite.config.ts package-lock.json "$pkg"; then
  echo "[bench] building the page into dist/" >&2
  node_modules/.bin/vite build --logLevel warn >&2
fi
if newer .cache/bench-dist/index.html bench/index.html bench/src bench/public bench/vite.config.mjs "$bench_pkg" package-lock.json; then
  echo "[bench] building the bench page into .cache/bench-dist/" >&2
  node_modules/.bin/vite build --config bench/vite.config.mjs >&2
fi
exec node bench/run.mjs "$@"
