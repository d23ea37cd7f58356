#!/usr/bin/env bash
# Fuzzes the engine's public API with hostile inputs (wasm/tests/proptest_utils):
# the cases natively (release, each under catch_unwind) and the same cases in
# the wasm build (the SIMD one the page prefers) run in node, where a panic is
# a trap, side by side. Usage:
#   scripts/fuzz.sh [cases]          (default 1000000)
#   scripts/fuzz.sh --wasm [cases]   the wasm part only (npm test runs a few hundred)
# TALKFACE_FUZZ_THREADS: native threads (1); FUZZ_WASM_JOBS: node processes
# sharing the wasm cases (1). Ends with one summary line: cases, panics,
# non-finite outputs; exits 1 on any, or when a run did not finish.
set -uo pipefail
cd "$(dirname "$0")/.."
native=1
if [[ ${1:-} == --wasm ]]; then
  native=0
  shift
fi
cases=${1:-1000000}
jobs=${FUZZ_WASM_JOBS:-1}
wasm=target/simd/wasm32-unknown-unknown/release/examples/fuzz_engine.wasm
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

# The target dir and flags of test.sh's SIMD check, so that the two share a build.
RUSTFLAGS="-C target-feature=+simd128" cargo build -q --release -p talkface --example fuzz_engine \
  --target wasm32-unknown-unknown --target-dir target/simd || exit 1
pids=()
start=$(date +%s)
if ((native)); then
  cargo test -q --release -p talkface --test prop_engine --no-run || exit 1
  echo "== $cases cases natively and in wasm ($jobs node process(es))"
  TALKFACE_FUZZ_CASES=$cases cargo test -q --release -p talkface --test prop_engine -- --nocapture >"$dir/native" 2>&1 &
  pids+=($!)
else
  echo "== $cases cases in wasm"
  : >"$dir/native"
fi
per=$(( (cases + jobs - 1) / jobs ))
for ((j = 0; j < jobs; j++)); do
  first=$((j * per))
  n=$(( cases - first < per ? cases - first : per ))
  node wasm/examples/fuzz_engine.mjs "$wasm" "$n" "$first" >"$dir/wasm$j" 2>&1 &
  pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid"; done
grep -hv '^test \|^running\|^$\|progress\|so far' "$dir"/native "$dir"/wasm*

# Totals from the closing lines "fuzz …: N cases, P panics, F non-finite outputs".
done_lines=$(grep -h '^fuzz [a-z]*: [0-9]* cases, ' "$dir"/native "$dir"/wasm* | wc -l)
if [[ $done_lines -ne $((jobs + native)) ]]; then
  echo "fuzz: a run did not finish (see its output above); $((jobs + native - done_lines)) of $((jobs + native)) missing"
  exit 1
fi
sum() { grep -h '^fuzz [a-z]*: [0-9]* cases, ' "$dir"/native "$dir"/wasm* | grep -o "[0-9]* $1" | awk '{ s += $1 } END { print s + 0 }'; }
p=$(sum panics)
f=$(sum 'non-finite outputs')
where=$( ((native)) && echo "natively and $cases in wasm" || echo "in wasm")
echo "fuzz: $cases cases $where in $(( $(date +%s) - start )) s: $p panics, $f non-finite outputs"
[[ $p -eq 0 && $f -eq 0 ]]
