/**
 * The face detector, worker-safe (no DOM): MediaPipe Face Mesh (BlazeFace
 * short range + the 468-landmark model, `public/models/facemesh/`) run by
 * TensorFlow.js on its wasm backend (SIMD where the browser has it, one
 * thread: threads need cross-origin isolation), through
 * `@tensorflow-models/face-landmarks-detection`'s `tfjs` runtime, which
 * follows MediaPipe's CPU graph (detection → region → landmarks, and in a
 * video the next frame's region from this frame's landmarks).
 *
 * Input is the RGBA the workers already hold (a decoded frame, a photo's
 * pixels): it becomes an RGB tensor directly, scaled down first when it is
 * larger than `MAX_SIDE` (box filter), so no canvas and no DOM are needed.
 * Measured in headless Chromium here (2 cores): loading 0.2–0.4 s, then
 * about 15–25 ms a 512×512 frame while tracking (bench: `npm run bench`).
 *
 * Two faces: the detector looks for up to `MAX_FACES`; a fresh search
 * (the first frame, after `reset`, a photo) follows the largest face, a
 * tracked frame the face nearest to the one followed in the frame before.
 *
 * Nothing is fetched from another origin: the models come from the app's
 * `models/facemesh/`, the backend's wasm from Vite `?url` imports.
 */
import * as tf from '@tensorflow/tfjs-core';
import '@tensorflow/tfjs-converter';
import { setWasmPaths } from '@tensorflow/tfjs-backend-wasm';
import wasmPlainUrl from '@tensorflow/tfjs-backend-wasm/dist/tfjs-backend-wasm.wasm?url';
import wasmSimdUrl from '@tensorflow/tfjs-backend-wasm/dist/tfjs-backend-wasm-simd.wasm?url';
import wasmThreadsUrl from '@tensorflow/tfjs-backend-wasm/dist/tfjs-backend-wasm-threaded-simd.wasm?url';
import {
  createDetector,
  SupportedModels,
  type FaceLandmarksDetector,
} from '@tensorflow-models/face-landmarks-detection';
import { regionAround, rgbTensor, toRegion, type NormRect, type Region } from './frame-input';
import { LANDMARK_STRIDE, MIN_LANDMARKS, RIGID_NUMBERS, mapLandmarks, plausibility, rigidPoints } from './mapping';

/** One face found in a frame, in pixels of the RGBA given to `detect`. */
export interface FrameDetection {
  /** The 26 mouth points (52 numbers, `mapping.ts` `mapLandmarks`). */
  points: Float32Array;
  /** The head's rigid landmarks (`RIGID_NUMBERS` numbers, `mapping.ts` `rigidPoints`). */
  rigid: Float32Array;
  /** All landmarks, `LANDMARK_STRIDE` numbers each (x, y, z; z in x's scale). */
  landmarks: Float32Array;
  /** `mapping.ts` `plausibility`, in [0, 1]. */
  score: number;
  /** Bounding box of the landmarks: x0, y0, x1, y1. */
  box: [number, number, number, number];
  /** With `settle`: the mouth points of the first run (the one-shot result, before settling). */
  firstPoints?: Float32Array;
}

export interface DetectFrameOptions {
  /**
   * The RGBA is the next frame (in either direction) of the same video as the
   * previous call: the face is followed from the region found there. Default
   * false: a new image, searched anew.
   */
  track?: boolean;
  /**
   * Extra runs on the same image, each from the region of the run before,
   * until the mouth points move less than `SETTLED_PX` (a still photo: the
   * first region comes from BlazeFace's box, which a wide-open mouth
   * overflows). Default 0.
   */
  settle?: number;
}

export interface FrameDetector {
  /** Runs both models once on blank input, so that the first real image does not pay for their first run. */
  warm(): Promise<void>;
  detect(
    rgba: Uint8Array | Uint8ClampedArray,
    w: number,
    h: number,
    o?: DetectFrameOptions,
  ): Promise<FrameDetection | null>;
  /** Forgets the face followed: the next call searches the whole image. */
  reset(): void;
  dispose(): void;
}

/** Thrown when the detector cannot run here (no WebAssembly, files missing). */
export class DetectorUnavailableError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'DetectorUnavailableError';
  }
}

/**
 * Longer sides above this are scaled down before detection (BlazeFace samples its 128×128 input
 * without filtering: on a large image the aliasing can hide the face). One scale for every call:
 * a key frame detected at one scale and its tracked frames at another disagree by a constant
 * offset. A phone's portrait video (720×1280) keeps its full size: its face is small, and at half
 * size Face Mesh's crop is upsampled (on the fixture d13: 1.91 px mean from the reference at
 * 1280, 2.12 at 640, 2.29 at 960; 24 instead of 20 ms a frame).
 */
export const MAX_SIDE = 1280;

const MAX_FACES = 2;
const SETTLED_PX = 0.25;

/** The app's root URL: in a build every chunk sits in `assets/`; in dev Vite serves from its base. */
function appRoot(): URL {
  if (import.meta.env.DEV) return new URL(import.meta.env.BASE_URL, self.location.origin);
  return new URL(/* @vite-ignore */ '../', import.meta.url);
}

let backend: Promise<void> | null = null;

function initBackend(): Promise<void> {
  backend ??= (async () => {
    setWasmPaths({
      'tfjs-backend-wasm.wasm': wasmPlainUrl,
      'tfjs-backend-wasm-simd.wasm': wasmSimdUrl,
      'tfjs-backend-wasm-threaded-simd.wasm': wasmThreadsUrl,
    });
    if (!(await tf.setBackend('wasm'))) throw new DetectorUnavailableError('the wasm backend did not start');
    await tf.ready();
  })().catch((e) => {
    backend = null;
    throw e instanceof DetectorUnavailableError ? e : new DetectorUnavailableError(String(e));
  });
  return backend;
}

type Face = Awaited<ReturnType<FaceLandmarksDetector['estimateFaces']>>[number];

/**
 * Landmarks of `face` in source pixels (`1 / k` times the detector's, which are in the pixels of
 * the region `reg` of the scaled image), or null when it has too few.
 */
function landmarksOf(face: Face, k: number, reg: Region | null): Float32Array | null {
  const kp = face.keypoints;
  if (kp.length < MIN_LANDMARKS) return null;
  const ox = reg?.x0 ?? 0;
  const oy = reg?.y0 ?? 0;
  const out = new Float32Array(kp.length * LANDMARK_STRIDE);
  for (let i = 0; i < kp.length; i++) {
    out[i * LANDMARK_STRIDE] = (kp[i].x + ox) / k;
    out[i * LANDMARK_STRIDE + 1] = (kp[i].y + oy) / k;
    out[i * LANDMARK_STRIDE + 2] = (kp[i].z ?? 0) / k;
  }
  return out;
}

function bbox(l: Float32Array): [number, number, number, number] {
  let x0 = Infinity,
    y0 = Infinity,
    x1 = -Infinity,
    y1 = -Infinity;
  for (let i = 0; i < l.length; i += LANDMARK_STRIDE) {
    x0 = Math.min(x0, l[i]);
    x1 = Math.max(x1, l[i]);
    y0 = Math.min(y0, l[i + 1]);
    y1 = Math.max(y1, l[i + 1]);
  }
  return [x0, y0, x1, y1];
}

type Box = [number, number, number, number];
const area = (b: Box) => (b[2] - b[0]) * (b[3] - b[1]);
const centreDistance = (a: Box, b: Box) => Math.hypot(a[0] + a[2] - b[0] - b[2], a[1] + a[3] - b[1] - b[3]) / 2;

/** The face to follow: the nearest to `last` when there is one, else the largest. */
function choose<F extends { box: Box }>(found: F[], last: Box | null): F {
  let best = found[0];
  for (const f of found.slice(1)) {
    if (last ? centreDistance(f.box, last) < centreDistance(best.box, last) : area(f.box) > area(best.box)) best = f;
  }
  return best;
}

function maxMove(a: Float32Array, b: Float32Array): number {
  let m = 0;
  for (let i = 0; i < a.length; i += 2) m = Math.max(m, Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1]));
  return m;
}

/** Loads the backend and both models (about 3 MB from the app's origin, once per worker). */
export async function createFrameDetector(): Promise<FrameDetector> {
  await initBackend();
  const root = appRoot();
  let model: FaceLandmarksDetector;
  try {
    model = await createDetector(SupportedModels.MediaPipeFaceMesh, {
      runtime: 'tfjs',
      refineLandmarks: false,
      maxFaces: MAX_FACES,
      detectorModelUrl: new URL('models/facemesh/facemesh-detection-short.json', root).href,
      landmarkModelUrl: new URL('models/facemesh/facemesh.json', root).href,
    });
  } catch (e) {
    throw new DetectorUnavailableError(`the face models did not load (${e instanceof Error ? e.message : String(e)})`);
  }
  let last: Box | null = null;

  /**
   * The detector's video state, from face-landmarks-detection 1.0.6's tfjs runtime: the regions
   * of the faces it follows (`prevFaceRectsFromLandmarks`, one per face returned, in order), and
   * `maxFaces`, below which count it runs BlazeFace on every frame. Once a face is chosen, only
   * its region is kept and `maxFaces` drops to 1, so that a tracked frame costs one landmark run
   * (no BlazeFace, no second face); a fresh search asks for `MAX_FACES` again. Left alone (the
   * package's own behaviour, slower) if a version lacks these fields.
   */
  const internals = model as unknown as { maxFaces?: number; prevFaceRectsFromLandmarks?: NormRect[] | null };
  const steerable = typeof internals.maxFaces === 'number' && 'prevFaceRectsFromLandmarks' in internals;
  const follow = (chosen: number | null) => {
    if (!steerable) return;
    const rects = internals.prevFaceRectsFromLandmarks;
    if (chosen === null || !rects || !rects[chosen]) {
      internals.maxFaces = MAX_FACES;
      return;
    }
    internals.prevFaceRectsFromLandmarks = [rects[chosen]];
    internals.maxFaces = 1;
  };

  /**
   * On a tracked frame the region of the one face followed, to convert only its pixels; the
   * detector's region is re-expressed in it (`regionDone` puts it back). Null: the whole frame.
   */
  const regionFor = (w: number, h: number): Region | null => {
    const rects = internals.prevFaceRectsFromLandmarks;
    if (!steerable || internals.maxFaces !== 1 || rects?.length !== 1) return null;
    const reg = regionAround(rects[0], w, h);
    if (reg) internals.prevFaceRectsFromLandmarks = [toRegion(rects[0], reg, w, h)];
    return reg;
  };
  const regionDone = (reg: Region | null, w: number, h: number) => {
    const rects = internals.prevFaceRectsFromLandmarks;
    if (reg && rects) internals.prevFaceRectsFromLandmarks = rects.map((r) => toRegion(r, reg, w, h, true));
  };

  /** One run: every face found, in source pixels, with its place in the detector's list. */
  const run = async (input: tf.Tensor3D, k: number, fresh: boolean, reg: Region | null = null) => {
    if (fresh) follow(null);
    const faces = await model.estimateFaces(input, { staticImageMode: fresh, flipHorizontal: false });
    const found: { l: Float32Array; box: Box; at: number }[] = [];
    faces.forEach((f, at) => {
      const l = landmarksOf(f, k, reg);
      if (l) found.push({ l, box: bbox(l), at });
    });
    return found;
  };

  return {
    async warm() {
      const blank = tf.zeros([128, 128, 3], 'float32') as tf.Tensor3D;
      try {
        await model.estimateFaces(blank, { staticImageMode: true });
        // The landmark model is only reached through a face: run it on its own (same package internals as above).
        const lm = (model as unknown as { landmarkModel?: { execute(x: tf.Tensor): tf.Tensor | tf.Tensor[] } })
          .landmarkModel;
        if (lm) {
          const x = tf.zeros([1, 192, 192, 3]);
          const outs = [lm.execute(x)].flat();
          await Promise.all(outs.map((t) => t.data()));
          tf.dispose([x, ...outs]);
        }
      } finally {
        blank.dispose();
        model.reset();
        follow(null);
      }
    },
    async detect(rgba, w, h, o = {}) {
      if (!(w > 0 && h > 0) || rgba.length < w * h * 4) return null;
      const track = !!o.track && last !== null;
      if (!track) {
        model.reset();
        follow(null);
        last = null;
      }
      const k = Math.min(1, MAX_SIDE / Math.max(w, h));
      const sw = Math.max(1, Math.round(w * k));
      const sh = Math.max(1, Math.round(h * k));
      const reg = track ? regionFor(sw, sh) : null;
      const input = rgbTensor(rgba, w, h, k, reg ?? undefined);
      try {
        let found = await run(input, k, !track, reg);
        if (!found.length) {
          last = null;
          model.reset();
          follow(null);
          return null;
        }
        let face = choose(found, last);
        let points = mapLandmarks(face.l);
        const firstPoints = points;
        follow(face.at);
        regionDone(reg, sw, sh);
        for (let i = 0; !reg && i < (o.settle ?? 0); i++) {
          found = await run(input, k, false);
          if (!found.length) break;
          const next = choose(found, face.box);
          const p = mapLandmarks(next.l);
          follow(next.at);
          const moved = maxMove(points, p);
          face = next;
          points = p;
          if (moved <= SETTLED_PX) break;
        }
        last = face.box;
        const rigid = new Float32Array(RIGID_NUMBERS);
        rigidPoints(face.l, rigid);
        const score = plausibility(points, face.l, w, h);
        return { points, rigid, landmarks: face.l, score, box: face.box, firstPoints };
      } finally {
        input.dispose();
      }
    },
    reset() {
      model.reset();
      follow(null);
      last = null;
    },
    dispose() {
      model.dispose();
    },
  };
}
