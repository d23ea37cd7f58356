/**
 * The engine as the workers see it: a small interface over the wasm-bindgen
 * module (`./wasm-pkg/talkface.js`). Only workers import this file; the UI
 * thread never runs the engine.
 *
 * `Tracker` and `Compositor` are looked up at run time: until the engine build
 * has them, stand-ins keep the page usable (the tracker keeps the reference
 * points, the compositor returns the photo) and `engineInfo().stub` says so.
 */
import init, * as wasm from './wasm-pkg/talkface.js';

export type TrackMode = 'robust' | 'thesis' | 'fixed';

export interface TrackStep {
  points: Float32Array; // 52 numbers
  state: number; // 0 opening, 1 closing
  changed: boolean;
  closed: number; // bit0..2 = closed-mouth shapes S1..S3
  mw0: number;
  mh0: number;
}

export interface EngineTracker {
  track(rgba: Uint8Array): TrackStep;
  free(): void;
}

export interface EngineCompositor {
  compose(frame: Uint8Array, fw: number, fh: number, framePoints: Float32Array): Uint8Array;
  free(): void;
}

export interface PointModel {
  names: string[];
  partners: [string, string][];
  midline: string[];
  groups: string[];
  template: [number, number][];
}

interface WasmTrackResult {
  readonly points: Float32Array;
  readonly state: number;
  readonly changed: boolean;
  readonly closed: number;
  readonly mw0: number;
  readonly mh0: number;
  free(): void;
}
interface WasmTracker {
  track(rgba: Uint8Array): WasmTrackResult;
  free(): void;
}
type WasmTrackerCtor = new (
  rgba: Uint8Array, width: number, height: number, points: Float32Array, mode: string, edgeThreshold: number,
) => WasmTracker;
interface WasmCompositor {
  compose(frame: Uint8Array, fw: number, fh: number, framePoints: Float32Array): Uint8Array;
  free(): void;
}
type WasmCompositorCtor = new (
  photo: Uint8Array, pw: number, ph: number, photoPoints: Float32Array, firstFramePoints: Float32Array,
  edgeThreshold: number, hEdge: number,
) => WasmCompositor;

let ready: Promise<void> | null = null;

/** Loads the wasm module once per worker. */
export function loadEngine(): Promise<void> {
  if (!ready) ready = init().then(() => undefined);
  return ready;
}

const mod = wasm as unknown as Record<string, unknown>;

export function engineInfo(): { tracker: boolean; compositor: boolean; stub: boolean } {
  const tracker = typeof mod.Tracker === 'function';
  const compositor = typeof mod.Compositor === 'function';
  return { tracker, compositor, stub: !tracker || !compositor };
}

export function pointModel(): PointModel {
  return JSON.parse(wasm.pointModel()) as PointModel;
}
export const fitTemplateToBox = (x0: number, y0: number, x1: number, y1: number): Float32Array =>
  wasm.fitTemplateToBox(x0, y0, x1, y1);
export const fillPoints = (names: string[], xy: Float32Array): Float32Array => wasm.fillPoints(names, xy);
export const symmetrize = (xy: Float32Array): Float32Array => wasm.symmetrize(xy);
export const pointProblems = (xy: Float32Array, w: number, h: number): string => wasm.pointProblems(xy, w, h);

function mw0(p: Float32Array): number {
  return p[12] - p[0]; // 8.3.x − 8.4.x
}
function mh0(p: Float32Array): number {
  return p[21] - p[5]; // 8.2.y − 8.9.y
}

export function createTracker(
  rgba: Uint8Array, width: number, height: number, points: Float32Array, mode: TrackMode, edgeThreshold: number,
): EngineTracker {
  const Ctor = mod.Tracker as WasmTrackerCtor | undefined;
  if (Ctor) {
    const t = new Ctor(rgba, width, height, points, mode, edgeThreshold);
    return {
      track(frame) {
        const r = t.track(frame);
        try {
          return { points: r.points.slice(), state: r.state, changed: r.changed, closed: r.closed, mw0: r.mw0, mh0: r.mh0 };
        } finally {
          r.free();
        }
      },
      free: () => t.free(),
    };
  }
  // Stand-in until the engine's tracker lands: points stay where they were placed.
  const fixed = points.slice();
  return {
    track: () => ({ points: fixed.slice(), state: 0, changed: false, closed: 0, mw0: mw0(fixed), mh0: mh0(fixed) }),
    free: () => undefined,
  };
}

export function createCompositor(
  photo: Uint8Array, pw: number, ph: number, photoPoints: Float32Array, firstFramePoints: Float32Array,
  edgeThreshold: number, hEdge: number,
): EngineCompositor {
  const Ctor = mod.Compositor as WasmCompositorCtor | undefined;
  if (Ctor) {
    const c = new Ctor(photo, pw, ph, photoPoints, firstFramePoints, edgeThreshold, hEdge);
    return { compose: (f, fw, fh, fp) => c.compose(f, fw, fh, fp), free: () => c.free() };
  }
  // Stand-in until the engine's compositor lands: the photo, unchanged.
  const copy = photo.slice();
  return { compose: () => copy, free: () => undefined };
}

/** mw0/mh0 of a point set, the thesis's FAPUs (Alg. 3.1 step 1.2), for the fallback paths. */
export const fapu = { mw0, mh0 };
