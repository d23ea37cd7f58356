// Runs span_simd_check.wasm (see span_simd_check.rs); exits 1 on a mismatch.
// check() calls no import: the wasm-bindgen ones are stubs that throw.
import { readFileSync } from 'node:fs';
const module = new WebAssembly.Module(readFileSync(process.argv[2]));
const imports = {};
for (const { module: m, name, kind } of WebAssembly.Module.imports(module)) {
  if (kind !== 'function') throw new Error(`unexpected import ${m}.${name} (${kind})`);
  (imports[m] ??= {})[name] = () => {
    throw new Error(`import ${m}.${name} called`);
  };
}
const bad = new WebAssembly.Instance(module, imports).exports.check();
console.log(`span mismatches: ${bad}`);
process.exit(bad === 0 ? 0 : 1);
