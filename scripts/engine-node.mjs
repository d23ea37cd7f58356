// The built engine (web/src/wasm-pkg/, written by `bash scripts/build-wasm.sh`) for Node scripts:
// one source for the 26 point names and their order, and the engine's functions on whole tracks.

import { existsSync, readFileSync } from 'node:fs';

const PKG = new URL('../web/src/wasm-pkg/', import.meta.url);

let glue = null;

/** The engine's module (web/src/wasm-pkg/talkface.js), initialised once; null when it is not built. */
export async function engineModule() {
  if (glue) return glue;
  const wasm = new URL('talkface_bg.wasm', PKG);
  if (!existsSync(wasm)) return null;
  const g = await import(new URL('talkface.js', PKG).href);
  g.initSync({ module: readFileSync(wasm) });
  glue = g;
  return glue;
}

/** The engine's `pointModel()` (see `PointModel` in web/src/wasm-pkg/talkface.d.ts), or null when it is not built. */
export async function enginePointModel() {
  return (await engineModule())?.pointModel() ?? null;
}

/**
 * What the page composes for a tracks JSON (talkface.tracks/1; web/src/points/compose-plan.ts):
 * the engine's `safeTrack` over its frames, heads and confidence. `{ frames, held, ranges }`,
 * `frames` as in the tracks JSON; null without an engine or without a confidence per frame.
 */
export async function composedTracks(t) {
  const e = await engineModule();
  if (!e || !Array.isArray(t.confidence)) return null;
  const n = t.frames.length;
  const pts = new Float32Array(n * 52);
  t.frames.forEach((f, i) => f.forEach(([x, y], k) => pts.set([x, y], i * 52 + 2 * k)));
  const head = Float32Array.from(t.head.flat());
  const conf = Float32Array.from(t.confidence, (c) => c ?? 1);
  // As the page: face flags only from guided tracks (else no evidence that the face is absent).
  const found = Array.isArray(t.faceFound) && t.mode === 'guided' ? Uint8Array.from(t.faceFound) : new Uint8Array(n).fill(1);
  const ref = t.referenceFrame;
  const r = e.safeTrack(pts, conf, found, t.fps, pts.slice(ref * 52, ref * 52 + 52), head);
  const frames = Array.from({ length: n }, (_, i) => Array.from({ length: 26 }, (_, k) => [r.points[i * 52 + 2 * k], r.points[i * 52 + 2 * k + 1]]));
  return { frames, held: r.held, ranges: r.ranges, low: e.lowConfidence() };
}
