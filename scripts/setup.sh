#!/usr/bin/env bash
# Installs whatever talkface needs and is missing; takes a second when all is there.
#   scripts/setup.sh          Rust wasm target, wasm-bindgen-cli (the version Cargo.lock pins), npm packages
#   scripts/setup.sh browser  also Chromium and ffmpeg (ffprobe), from the system's packages
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf '[setup] %s\n' "$*"; }

if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  say "adding Rust target wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

want=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p')
have=$(wasm-bindgen --version 2>/dev/null | awk '{print $2}' || true)
if [ -z "$want" ]; then
  echo "[setup] Cargo.lock does not pin wasm-bindgen; run cargo generate-lockfile" >&2
  exit 1
fi
if [ "$want" != "$have" ]; then
  # --locked fails on this registry mirror (a dependency version is missing): install without it.
  say "installing wasm-bindgen-cli $want (found '${have:-none}'), about 4 minutes on 2 cores"
  cargo install wasm-bindgen-cli --version "=$want"
fi

stamp=node_modules/.talkface-lock
if ! cmp -s package-lock.json "$stamp" 2>/dev/null; then
  say "installing npm packages"
  npm ci --no-audit --no-fund
  cp package-lock.json "$stamp"
fi

if [ "${1:-}" = browser ]; then
  missing=()
  [ -x /usr/bin/chromium ] || missing+=(chromium)
  command -v ffprobe >/dev/null 2>&1 || missing+=(ffmpeg)
  if [ ${#missing[@]} -gt 0 ]; then
    say "installing ${missing[*]} from Debian's packages"
    sudo_cmd=()
    [ "$(id -u)" = 0 ] || sudo_cmd=(sudo)
    "${sudo_cmd[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
fi
