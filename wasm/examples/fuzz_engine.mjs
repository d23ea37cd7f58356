// Runs the fuzz cases of fuzz_engine.wasm (see fuzz_engine.rs) in node:
//   node fuzz_engine.mjs <wasm> [cases] [first seed]
// A panic in the wasm build is a trap; it is counted with its message (left
// in memory by the panic hook), and a fresh instance takes the next case,
// since a trapped one is unusable. Prints one closing line:
//   fuzz wasm: <cases> cases, <panics> panics, <n> non-finite outputs
// and exits 1 when either count is not 0.
import { readFileSync } from 'node:fs';

const module = new WebAssembly.Module(readFileSync(process.argv[2]));
const cases = Number(process.argv[3] ?? 1000);
const first = Number(process.argv[4] ?? 0);
const imports = {};
for (const { module: m, name, kind } of WebAssembly.Module.imports(module)) {
  if (kind !== 'function') throw new Error(`unexpected import ${m}.${name} (${kind})`);
  (imports[m] ??= {})[name] = () => {
    throw new Error(`import ${m}.${name} called`);
  };
}
const fresh = () => new WebAssembly.Instance(module, imports).exports;
const message = (ex) => {
  const mem = new Uint8Array(ex.memory.buffer);
  let p = ex.panic_message();
  const start = p;
  while (p < mem.length && mem[p] !== 0) p++;
  return new TextDecoder().decode(mem.subarray(start, p));
};

// First, that a panic is seen, with its message.
let ex = fresh();
try {
  ex.panic_on_purpose(3);
  throw new Error('panic_on_purpose returned');
} catch (e) {
  if (!(e instanceof WebAssembly.RuntimeError) || !message(ex).includes('index out of bounds')) {
    console.error(`fuzz wasm: a deliberate panic was not seen as one (${e}; message "${message(ex)}")`);
    process.exit(1);
  }
}
ex = fresh();
let panics = 0;
let nonFinite = 0;
const seen = new Map();
for (let seed = first; seed < first + cases; seed++) {
  if (seed > first && (seed - first) % 100000 === 0) {
    console.log(`fuzz wasm: ${seed - first} cases from ${first} done, ${panics} panics, ${nonFinite} non-finite so far`);
  }
  try {
    nonFinite += ex.run_case(seed);
  } catch (e) {
    if (!(e instanceof WebAssembly.RuntimeError)) throw e;
    panics++;
    // The hook wrote the message before the trap; the pointer is a constant of the module.
    const msg = (message(ex) || e.message).split('\n')[0];
    const s = seen.get(msg) ?? { n: 0, seed };
    s.n++;
    seen.set(msg, s);
    ex = fresh();
  }
}
for (const [msg, { n, seed }] of seen) console.log(`${n} × ${msg} (first seed ${seed})`);
console.log(`fuzz wasm: ${cases} cases, ${panics} panics, ${nonFinite} non-finite outputs`);
process.exit(panics === 0 && nonFinite === 0 ? 0 : 1);
