/**
 * The engine as the workers see it: a small interface over the wasm-bindgen
 * module (`web/src/wasm-pkg/talkface.js`, built from wasm/src/wasm_api.rs, whose
 * TypeScript types — `PointModel`, `TrackStep`, `TrackMode`… — it re-exports).
 * Only workers import this file; the UI thread never runs the engine.
 *
 * `loadEngine` checks that the build has every class and function the page
 * uses; an engine built without one (an old `wasm-pkg/`) is a load error
 * that names what is missing, never a silent substitute.
 */
import init, * as wasm from '../wasm-pkg/talkface.js';
import type { PointModel, SafeTrack, TrackMode, TrackStep } from '../wasm-pkg/talkface.js';
import simdWasmUrl from '../wasm-pkg/talkface_simd_bg.wasm?url';

export type {
  GuideUse,
  MouthState,
  PointModel,
  PointSpan,
  SafeTrack,
  TrackMode,
  TrackStep,
} from '../wasm-pkg/talkface.js';

/** A 29-byte module with one SIMD instruction (i32x4.splat): valid only where wasm SIMD runs. */
const SIMD_PROBE = new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 8, 1, 6, 0, 65, 0, 253, 17, 11,
]);
/** True where the engine's +simd128 build runs (scripts/build-wasm.sh); else the plain build loads. */
export const engineSimd = WebAssembly.validate(SIMD_PROBE);

/**
 * Detector guidance for `createTracker` in `guided` mode (the page's default: robust tracking
 * pulled frame by frame towards the face detector's points, the engine's `guide` module; the job
 * worker runs the detector on each frame before tracking it, points/track-video.ts).
 */
export interface TrackerGuide {
  /** The detector's 52 numbers on the reference frame (NaN or empty: no face there). */
  reference: Float32Array;
  /** How strongly each frame's detection pulls, in [0, 1]; absent: the engine's default (wasm/src/guide.rs `GuideParams::default`). */
  gain?: number;
  /**
   * The detector's rigid head landmarks on the reference frame (x, y pairs, frame-detector.ts `rigid`):
   * with them each `TrackStep.head` is the head's similarity from the landmarks of that frame, and
   * the compositor carries only the mouth's own motion to the photo. Absent or unusable: no head.
   */
  headReference?: Float32Array;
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

/** What the page needs from the engine build (the classes and functions of wasm/src/wasm_api.rs). */
const REQUIRED = [
  'Tracker',
  'Compositor',
  'pointModel',
  'fitTemplateToBox',
  'fillPoints',
  'symmetrize',
  'pointProblems',
  'safeTrack',
  'lowConfidence',
] as const;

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

let model: PointModel | null = null;

/** The engine's point model (names, partners, mid-line, MW0/MH0 definitions…), fetched once. */
export function pointModel(): PointModel {
  model ??= wasm.pointModel();
  return model;
}
export const fitTemplateToBox = (x0: number, y0: number, x1: number, y1: number): Float32Array =>
  wasm.fitTemplateToBox(x0, y0, x1, y1);
export const fillPoints = (names: string[], xy: Float32Array): Float32Array => wasm.fillPoints(names, xy);
export const symmetrize = (xy: Float32Array): Float32Array => wasm.symmetrize(xy);
export const pointProblems = (xy: Float32Array, w: number, h: number): string => wasm.pointProblems(xy, w, h);
/** Below this `TrackStep.confidence` a frame is doubtful (the engine's `confidence::LOW`). */
export const lowConfidence = (): number => wasm.lowConfidence();

/**
 * What to compose on each frame of a whole track (the engine's `hold` module): doubtful frames
 * (confidence below `lowConfidence()`) hold or interpolate the confident frames' shapes, ramped;
 * more than 0.5 s without a face eases to `neutral` over 0.2 s and back.
 * `points`: 52 numbers a frame (the points the page composes); `confidence`: one a frame;
 * `found`: one a frame, non-zero where the detector found the face; `neutral`: the reference
 * frame's 52 numbers. With `head` (4 numbers a frame, `TrackStep.head`) the rules apply to the
 * shapes with the head's motion undone, and each result follows its frame's head. Throws on
 * lengths that disagree or a bad frame rate.
 */
export const safeTrack = (
  points: Float32Array,
  confidence: Float32Array,
  found: Uint8Array,
  fps: number,
  neutral: Float32Array,
  head?: Float32Array,
): SafeTrack => wasm.safeTrack(points, confidence, found, fps, neutral, head);

/** Index in a 52-number point list of coordinate `axis` (0 x, 1 y) of the named point. */
function coordinate(m: PointModel, name: string, axis: 0 | 1): number {
  return 2 * m.names.indexOf(name) + axis;
}

/** MW0 and MH0 of a point set, the thesis's FAPUs (Alg. 3.1 step 1.2), as `pointModel()` defines them. */
export const fapu = {
  mw0: (p: Float32Array): number => {
    const m = pointModel();
    return p[coordinate(m, m.mw0.to, 0)] - p[coordinate(m, m.mw0.from, 0)];
  },
  mh0: (p: Float32Array): number => {
    const m = pointModel();
    return p[coordinate(m, m.mh0.to, 1)] - p[coordinate(m, m.mh0.from, 1)];
  },
};

export function createTracker(
  rgba: Uint8Array,
  width: number,
  height: number,
  points: Float32Array,
  mode: TrackMode,
  edgeThreshold: number,
  guide?: TrackerGuide,
): EngineTracker {
  if (mode === 'guided' && !guide) throw new Error("guided tracking needs the detector's points");
  const t = new wasm.Tracker(rgba, width, height, points, mode, edgeThreshold);
  const g = mode === 'guided' ? guide : undefined; // the other modes take no detections
  if (g) t.setGuide(g.reference, g.gain ?? Number.NaN); // NaN: the engine's default
  const withHead = !!g?.headReference && t.setGuideHead(g.headReference);
  return {
    headFollowed: withHead,
    track(frame, detected, rigid) {
      t.inputView().set(frame); // straight into engine memory, one copy less
      return t.trackInput(g ? detected : undefined, withHead ? rigid : undefined);
    },
    free: () => t.free(),
  };
}

export function createCompositor(
  photo: Uint8Array,
  pw: number,
  ph: number,
  photoPoints: Float32Array,
  firstFramePoints: Float32Array,
  edgeThreshold: number,
  hEdge: number,
): EngineCompositor {
  const c = new wasm.Compositor(photo, pw, ph, photoPoints, firstFramePoints, edgeThreshold, hEdge);
  // Fewer copies: the frame goes straight into wasm memory, the result is read from there.
  return {
    compose: (f, fw, fh, fp, head) => {
      // Only the rows the compositor reads (the frame's inner mouth) are copied in.
      const [y0, y1] = c.inputRows(fh, fp);
      c.inputView(fw, fh).set(f.subarray(y0 * fw * 4, y1 * fw * 4), y0 * fw * 4);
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
