// Runs span_simd_check.wasm (see span_simd_check.rs); exits 1 on a mismatch.
// With `--bench` after the path it also prints ns per pixel of spans of a few
// lengths (min/median of 7). check() and bench() call no import: the
// wasm-bindgen ones are stubs that throw.
import { readFileSync } from 'node:fs';
const module = new WebAssembly.Module(readFileSync(process.argv[2]));
const imports = {};
for (const { module: m, name, kind } of WebAssembly.Module.imports(module)) {
  if (kind !== 'function') throw new Error(`unexpected import ${m}.${name} (${kind})`);
  (imports[m] ??= {})[name] = () => {
    throw new Error(`import ${m}.${name} called`);
  };
}
const { check, bench } = new WebAssembly.Instance(module, imports).exports;
const bad = check();
console.log(`span mismatches: ${bad}`);
if (process.argv[3] === '--bench') {
  const res = [];
  for (const len of [1, 2, 4, 8, 64]) {
    const reps = Math.round(4e6 / len);
    bench(len, reps);
    const ts = [];
    for (let k = 0; k < 7; k++) {
      const t0 = performance.now();
      bench(len, reps);
      ts.push(((performance.now() - t0) * 1e6) / (reps * len));
    }
    ts.sort((a, b) => a - b);
    res.push(`len ${len}: ${ts[0].toFixed(2)}/${ts[3].toFixed(2)}`);
  }
  console.log(`ns/px ${res.join('  ')}`);
}
process.exit(bad === 0 ? 0 : 1);
