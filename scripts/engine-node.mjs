// The engine's point model for Node scripts, read from the built engine (web/src/wasm-pkg/, written
// by `bash scripts/build-wasm.sh`): one source for the 26 point names and their order.

import { existsSync, readFileSync } from 'node:fs';

const PKG = new URL('../web/src/wasm-pkg/', import.meta.url);

/** The engine's `pointModel()` (see `PointModel` in web/src/wasm-pkg/talkface.d.ts), or null when it is not built. */
export async function enginePointModel() {
  const wasm = new URL('talkface_bg.wasm', PKG);
  if (!existsSync(wasm)) return null;
  const glue = await import(new URL('talkface.js', PKG).href);
  glue.initSync({ module: readFileSync(wasm) });
  return glue.pointModel();
}
