/**
 * The engine as the workers see it: a small interface over the wasm-bindgen
 * module (`./wasm-pkg/talkface.js`). Only workers import this file; the UI
 * thread never runs the engine.
 *
 * `loadEngine` checks that the build has every class and function the page
 * uses; an engine built without one (an old `wasm-pkg/`) is a load error
 * that names what is missing, never a silent substitute.
 */
import init, * as wasm from './wasm-pkg/talkface.js';
import simdWasmUrl from './wasm-pkg/talkface_simd_bg.wasm?url';

/** A 29-byte module with one SIMD instruction (i32x4.splat): valid only where wasm SIMD runs. */
const SIMD_PROBE = new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 8, 1, 6, 0, 65, 0, 253, 17, 11,
]);
/** True where the engine's +simd128 build runs (scripts/build-wasm.sh); else the plain build loads. */
export const engineSimd = WebAssembly.validate(SIMD_PROBE);

/**
 * `robust` (the engine's default) estimates the head's motion as a shift; `guided` (the page's
 * default) is robust pulled frame by frame towards the face detector's points (the engine's
 * `guide` module; the page runs the detector first, guide-pass.ts), with the head's similarity
 * from the detector's rigid landmarks (`landmark_head`) in `TrackStep.head`; `stabilized` removes the
 * head's similarity (turn, scale) before tracking; `thesis` and `fixed` are chapter 3 and its
 * fixed-window baseline.
 */
export type TrackMode = 'guided' | 'stabilized' | 'robust' | 'thesis' | 'fixed';

/** Detector guidance for `createTracker` in `guided` mode. */
export interface TrackerGuide {
  /** The detector's 52 numbers on the reference frame (NaN or empty: no face there). */
  reference: Float32Array;
  /** How strongly each frame's detection pulls, in [0, 1]; absent: the engine's default (wasm/src/guide.rs `GuideParams::default`). */
  gain?: number;
  /**
   * The detector's rigid head landmarks on the reference frame (x, y pairs, guide-pass.ts `rigid`):
   * with them each `TrackStep.head` is the head's similarity from the landmarks of that frame, and
   * the compositor carries only the mouth's own motion to the photo. Absent or unusable: no head.
   */
  headReference?: Float32Array;
}

export interface TrackStep {
  points: Float32Array; // 52 numbers, image coordinates
  /** The head's similarity [a, b, tx, ty], reference frame → this frame (the identity except in `stabilized` and `guided`). */
  head: Float32Array;
  state: number; // 0 opening, 1 closing
  changed: boolean;
  closed: number; // bit0..2 = closed-mouth shapes S1..S3
  mw0: number;
  mh0: number;
  /** `guided` mode: 0 no detection on this frame, 1 detection too far off (ignored), 2 used. */
  guide: number;
}

export interface EngineTracker {
  /** `detected`: the detector's 52 numbers on this frame (`guided` mode; NaN: no face); `rigid` its head landmarks (see `TrackerGuide.headReference`). */
  track(rgba: Uint8Array, detected?: Float32Array, rigid?: Float32Array): TrackStep;
  /** Whether `TrackStep.head` follows the detector's head landmarks (guided mode with usable ones). */
  readonly headFollowed: boolean;
  free(): void;
}

export interface EngineCompositor {
  /** Photo-sized RGBA; a view into engine memory, valid until the next call: copy or use at once. */
  /** `head` (a frame's `TrackStep.head`): the mouth's shape comes from the points with the head's motion undone. */
  compose(frame: Uint8Array, fw: number, fh: number, framePoints: Float32Array, head?: Float32Array): Uint8Array;
  /** The engine's fw × fh RGBA input buffer (a view into engine memory): fill it, then call `composeInput` before any other engine call. */
  inputView(fw: number, fh: number): Uint8Array;
  /** Composes the frame left in `inputView`; the photo-sized RGBA result, as `compose` gives it. */
  composeInput(fw: number, fh: number, framePoints: Float32Array, head?: Float32Array): Uint8Array;
  free(): void;
}

export interface PointModel {
  names: string[];
  partners: [string, string][];
  midline: string[];
  groups: string[];
  template: [number, number][];
}

/** What the page needs from the engine build (classes and functions of `wasm/src/api.rs`). */
const REQUIRED = ['Tracker', 'Compositor', 'pointModel', 'fitTemplateToBox', 'fillPoints', 'symmetrize', 'pointProblems'] as const;

/** Names in `REQUIRED` that the loaded module does not export (empty for a complete build). */
export function missingExports(mod: Record<string, unknown> = wasm as unknown as Record<string, unknown>): string[] {
  return REQUIRED.filter((name) => typeof mod[name] !== 'function');
}

let ready: Promise<void> | null = null;

/** Loads the wasm module once per worker; rejects when the build lacks part of the engine. */
export function loadEngine(): Promise<void> {
  if (!ready) {
    // Both builds share one JS glue; without an argument it loads the plain talkface_bg.wasm.
    ready = init(engineSimd ? { module_or_path: simdWasmUrl } : undefined).then(() => {
      const missing = missingExports();
      if (missing.length) {
        throw new Error(`this engine build has no ${missing.join(', ')}: rebuild it with bash scripts/build-wasm.sh`);
      }
    });
  }
  return ready;
}

export function pointModel(): PointModel {
  return JSON.parse(wasm.pointModel()) as PointModel;
}
export const fitTemplateToBox = (x0: number, y0: number, x1: number, y1: number): Float32Array =>
  wasm.fitTemplateToBox(x0, y0, x1, y1);
export const fillPoints = (names: string[], xy: Float32Array): Float32Array => wasm.fillPoints(names, xy);
export const symmetrize = (xy: Float32Array): Float32Array => wasm.symmetrize(xy);
export const pointProblems = (xy: Float32Array, w: number, h: number): string => wasm.pointProblems(xy, w, h);

/** MW0 and MH0 of a point set, the thesis's FAPUs (Alg. 3.1 step 1.2), for the reference frame's row. */
export const fapu = {
  mw0: (p: Float32Array): number => p[12] - p[0], // 8.3.x − 8.4.x
  mh0: (p: Float32Array): number => p[21] - p[5], // 8.2.y − 8.9.y
};

const NO_DETECTION = new Float32Array(0);

export function createTracker(
  rgba: Uint8Array, width: number, height: number, points: Float32Array, mode: TrackMode, edgeThreshold: number,
  guide?: TrackerGuide,
): EngineTracker {
  if (mode === 'guided' && !guide) throw new Error('guided tracking needs the detector\'s points');
  const t = new wasm.Tracker(rgba, width, height, points, mode === 'guided' ? 'robust' : mode, edgeThreshold);
  const guided = mode === 'guided' && !!guide;
  if (guided) t.setGuide(guide.reference, guide.gain ?? Number.NaN); // NaN: the engine's default
  const withHead = guided && !!guide.headReference && t.setGuideHead(guide.headReference);
  return {
    headFollowed: withHead,
    track(frame, detected, rigid) {
      t.inputView().set(frame); // straight into engine memory, one copy less
      const r = withHead
        ? t.trackInputGuidedHead(detected ?? NO_DETECTION, rigid ?? NO_DETECTION)
        : guided ? t.trackInputGuided(detected ?? NO_DETECTION) : t.trackInput();
      try {
        return {
          points: r.points.slice(), head: r.head.slice(), state: r.state, changed: r.changed, closed: r.closed,
          mw0: r.mw0, mh0: r.mh0, guide: r.guide,
        };
      } finally {
        r.free();
      }
    },
    free: () => t.free(),
  };
}

export function createCompositor(
  photo: Uint8Array, pw: number, ph: number, photoPoints: Float32Array, firstFramePoints: Float32Array,
  edgeThreshold: number, hEdge: number,
): EngineCompositor {
  const c = new wasm.Compositor(photo, pw, ph, photoPoints, firstFramePoints, edgeThreshold, hEdge);
  // Fewer copies: the frame goes straight into wasm memory, the result is read from there.
  return {
    compose: (f, fw, fh, fp, head) => {
      // Only the rows the compositor reads (the frame's inner mouth) are copied in.
      const rows = c.inputRows(fh, fp);
      const a = (rows >>> 16) * fw * 4, b = (rows & 0xffff) * fw * 4;
      c.inputView(fw, fh).set(f.subarray(a, b), a);
      c.composeInput(fw, fh, fp, head);
      return c.outputView();
    },
    inputView: (fw, fh) => c.inputView(fw, fh),
    composeInput: (fw, fh, fp, head) => {
      c.composeInput(fw, fh, fp, head);
      return c.outputView();
    },
    free: () => c.free(),
  };
}
