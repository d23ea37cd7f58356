/**
 * Automatic first placement of the 26 mouth points (the
 * thesis's future work, §6.2): MediaPipe Face Mesh finds the face and its
 * 468 landmarks, `mapping.ts` turns them into the thesis's points.
 *
 * Offline: every file the detector needs (its script, wasm, packed model
 * `.data` and graph `.binarypb`) comes from the npm package
 * `@mediapipe/face_mesh`, imported here with Vite's `?url&no-inline`, so
 * Vite serves them from the app's origin in dev and emits them into the
 * build's `assets/` (hashed names); `locateFile` points MediaPipe at those
 * URLs. Nothing is fetched from any other origin.
 *
 * Main thread only: the legacy solution runs a WebGL graph on a DOM canvas
 * (it has a worker path, but that needs a classic worker with
 * `importScripts`). The browser loads about 10.5 MB once (the SIMD wasm,
 * the model `.data`, the scripts; the non-SIMD wasm only where SIMD is
 * missing). In headless Chromium with software WebGL (SwiftShader, 2 cores)
 * one Face Mesh run takes 60–140 ms and one image 5–18 runs (see
 * `MAX_RUNS`), 0.5–1.3 s; the very first run adds about 2.5 s of warm-up.
 * A `track`ed video frame is one run.
 *
 * Against the fixtures' reference (the same model run by MediaPipe's Python
 * CPU graph) the settled landmarks here sit about 0.6–0.9 px up and left of
 * it, by the same amount for every point of a clip (after removing that
 * offset, 0.15–0.35 px remain). It is not corrected: nothing tells which of
 * the two implementations is closer to the face.
 *
 * Face Mesh runs with its own thresholds (face detection 0.5, face presence
 * 0.5): in this package version, setting `minDetectionConfidence` or
 * `minTrackingConfidence` replaces the detector calculator's options and
 * the graph fails to open ("options_.has_num_classes()").
 *
 * The points are not symmetrized: pass `symmetrize` (e.g. the engine's wasm
 * symmetrize) in the options to apply the symmetry adjustment of §4.2.2.
 */

import faceMeshScriptUrl from '@mediapipe/face_mesh/face_mesh.js?url&no-inline';
import graphUrl from '@mediapipe/face_mesh/face_mesh.binarypb?url&no-inline';
import assetsLoaderUrl from '@mediapipe/face_mesh/face_mesh_solution_packed_assets_loader.js?url&no-inline';
import assetsDataUrl from '@mediapipe/face_mesh/face_mesh_solution_packed_assets.data?url&no-inline';
import simdJsUrl from '@mediapipe/face_mesh/face_mesh_solution_simd_wasm_bin.js?url&no-inline';
import simdWasmUrl from '@mediapipe/face_mesh/face_mesh_solution_simd_wasm_bin.wasm?url&no-inline';
import wasmJsUrl from '@mediapipe/face_mesh/face_mesh_solution_wasm_bin.js?url&no-inline';
import wasmUrl from '@mediapipe/face_mesh/face_mesh_solution_wasm_bin.wasm?url&no-inline';
import type { FaceMesh as FaceMeshType, Results } from '@mediapipe/face_mesh';
import { LANDMARK_STRIDE, MIN_LANDMARKS, mapLandmarks, plausibility } from './mapping';

export {
  POINT_NAMES,
  N_POINTS,
  LANDMARK_STRIDE,
  ANCHORS,
  DIRECT,
  RIGID,
  rigidPoints,
  OUTER_UPPER,
  OUTER_LOWER,
  INNER_UPPER,
  INNER_LOWER,
  mapLandmarks,
} from './mapping';

/** What `detectMouthPoints` finds. */
export interface MouthDetection {
  /** 52 numbers: x, y of the 26 points in the order of `wasm/src/points.rs` `NAMES`, in pixels of the source. */
  points: Float32Array;
  /** Face Mesh's landmarks in pixels of the source, `LANDMARK_STRIDE` (3) numbers each: x, y, z (z in x's scale). */
  landmarks: Float32Array;
  /** Plausibility in [0, 1] (see `plausibility` in mapping.ts); Face Mesh reports no confidence. */
  score: number;
}

export type DetectSource = ImageBitmap | HTMLCanvasElement | OffscreenCanvas | ImageData;

export interface DetectorOptions {
  /** Face Mesh's attention model for lips, eyes and irises (478 landmarks). Default false, as the fixtures' reference. */
  refineLandmarks?: boolean;
  /**
   * Most Face Mesh runs per image (see `MAX_RUNS`): 1 gives Face Mesh's
   * one-shot result, more let the landmarks settle. Default 10.
   */
  maxRuns?: number;
}

export interface DetectOptions {
  /**
   * The source is the next frame of the same video as the previous call:
   * Face Mesh keeps tracking the face from the landmarks it found there
   * (faster and steadier; the fixtures' references were made this way).
   * Default false: every call is a new image and the face is searched anew.
   */
  track?: boolean;
  /** Applied to the 52 numbers before they are returned, e.g. the engine's symmetry adjustment (§4.2.2). */
  symmetrize?: (points: Float32Array) => Float32Array;
}

/** Thrown when the detector cannot run here (no WebGL, scripts failed to load). Fall back to the manual box. */
export class DetectorUnavailableError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'DetectorUnavailableError';
  }
}

/** File name asked for by MediaPipe → URL on our origin. */
const FILES: Record<string, string> = {
  'face_mesh.binarypb': graphUrl,
  'face_mesh_solution_packed_assets_loader.js': assetsLoaderUrl,
  'face_mesh_solution_packed_assets.data': assetsDataUrl,
  'face_mesh_solution_simd_wasm_bin.js': simdJsUrl,
  'face_mesh_solution_simd_wasm_bin.wasm': simdWasmUrl,
  'face_mesh_solution_wasm_bin.js': wasmJsUrl,
  'face_mesh_solution_wasm_bin.wasm': wasmUrl,
};

function locateFile(file: string): string {
  const url = FILES[file];
  if (!url) throw new DetectorUnavailableError(`MediaPipe asked for an unknown file: ${file}`);
  return url;
}

/**
 * Longest side of the image the face is searched in. Larger sources are
 * scaled down with the canvas's smoothing first: Face Mesh's GPU graph
 * samples its 128×128 detector input without filtering, and on large
 * images (the 720×1280 Mona Lisa) the aliasing hides the face.
 */
const SEARCH_SIDE = 640;

/**
 * When the face found in the scaled-down image lost detail (its box is
 * smaller than this many pixels there but larger in the source), a second
 * pass runs on a square crop of the source around the face, at up to this
 * size: Face Mesh's landmark model sees the face at 192×192.
 */
const DETAIL_SIDE = 256;

/** The second pass's crop is this many face-box sizes wide. */
const CROP_FACTOR = 2;

/**
 * Refinement: Face Mesh's landmarks depend on the face region they are
 * computed in. The first run takes it from the face detector's box, which
 * is poor on a wide-open mouth (the jaw drops out of it: 10–18 px errors on
 * d18); each further run on the same image takes it from the landmarks of
 * the run before, as Face Mesh does when it tracks a video. Runs repeat
 * until none of the 26 mouth points moves more than `SETTLED_PX` (source
 * pixels), at most `DetectorOptions.maxRuns` (default `MAX_RUNS`) in all.
 */
const MAX_RUNS = 10;
const SETTLED_PX = 0.25;

interface State {
  mesh: FaceMeshType;
  options: Required<DetectorOptions>;
  pending: ((r: Results) => void) | null;
  /** Size of the image the tracker last found a face in, if it was the whole source. */
  tracked: string | null;
}

let state: Promise<State> | null = null;
let queue: Promise<unknown> = Promise.resolve();
let searchCanvas: HTMLCanvasElement | null = null;
let cropCanvas: HTMLCanvasElement | null = null;
let imageDataCanvas: HTMLCanvasElement | null = null;
let blankCanvas: HTMLCanvasElement | null = null;

function loadScript(url: string): Promise<void> {
  const g = globalThis as unknown as { FaceMesh?: unknown };
  if (g.FaceMesh) return Promise.resolve();
  return new Promise((resolve, reject) => {
    const s = document.createElement('script');
    s.src = url;
    s.async = true;
    s.onload = () => resolve();
    s.onerror = () => reject(new DetectorUnavailableError('could not load the face detector script'));
    document.head.appendChild(s);
  });
}

function hasWebGL(): boolean {
  try {
    const c = document.createElement('canvas');
    return !!(c.getContext('webgl2') || c.getContext('webgl'));
  } catch {
    return false;
  }
}

async function create(options: Required<DetectorOptions>): Promise<State> {
  if (typeof document === 'undefined') {
    throw new DetectorUnavailableError('the face detector runs on the page (main thread) only');
  }
  // Checked first: MediaPipe itself calls alert() when WebGL is missing.
  if (!hasWebGL()) throw new DetectorUnavailableError('this browser has no WebGL: place the points by hand');
  await loadScript(faceMeshScriptUrl);
  const Ctor = (globalThis as unknown as { FaceMesh?: typeof FaceMeshType }).FaceMesh;
  if (!Ctor) throw new DetectorUnavailableError('the face detector script did not define FaceMesh');
  const mesh = new Ctor({ locateFile });
  mesh.setOptions({
    maxNumFaces: 1,
    refineLandmarks: options.refineLandmarks,
    selfieMode: false,
  });
  const st: State = { mesh, options, pending: null, tracked: null };
  mesh.onResults((r) => {
    const p = st.pending;
    st.pending = null;
    p?.(r);
  });
  try {
    await mesh.initialize();
  } catch (e) {
    mesh.close().catch(() => undefined);
    throw new DetectorUnavailableError(
      `the face detector did not start: ${e instanceof Error ? e.message : String(e)}`,
    );
  }
  return st;
}

/**
 * Loads the detector (about 10 MB from the app's origin, once). Called by
 * `detectMouthPoints` when needed; call it early to hide the load time.
 * Calling it with other options reloads the detector.
 */
export function initDetector(options: DetectorOptions = {}): Promise<void> {
  const opts: Required<DetectorOptions> = {
    refineLandmarks: options.refineLandmarks ?? false,
    maxRuns: Math.max(1, Math.round(options.maxRuns ?? MAX_RUNS)),
  };
  const run = async () => {
    if (state) {
      const cur = await state.catch(() => null);
      if (cur && cur.options.refineLandmarks === opts.refineLandmarks) {
        cur.options.maxRuns = opts.maxRuns;
        return;
      }
      if (cur) await cur.mesh.close();
      state = null;
    }
    state = create(opts);
    try {
      await state;
    } catch (e) {
      state = null;
      throw e;
    }
  };
  const p = queue.then(run, run);
  queue = p.catch(() => undefined);
  return p;
}

/** Frees the detector (its WebGL context and wasm memory). */
export function disposeDetector(): Promise<void> {
  const run = async () => {
    const s = state;
    state = null;
    const cur = s ? await s.catch(() => null) : null;
    if (cur) await cur.mesh.close();
  };
  const p = queue.then(run, run);
  queue = p.catch(() => undefined);
  return p;
}

/** A canvas drawing of `src` (or of its region `sx, sy, sw, sh`) at `dw × dh`, smoothed. */
function draw(
  canvas: HTMLCanvasElement,
  src: DetectSource,
  sx: number,
  sy: number,
  sw: number,
  sh: number,
  dw: number,
  dh: number,
): HTMLCanvasElement {
  canvas.width = dw;
  canvas.height = dh;
  const ctx = canvas.getContext('2d');
  if (!ctx) throw new DetectorUnavailableError('no 2D canvas to prepare the image');
  let from: CanvasImageSource;
  if (src instanceof ImageData) {
    imageDataCanvas ??= document.createElement('canvas');
    imageDataCanvas.width = src.width;
    imageDataCanvas.height = src.height;
    imageDataCanvas.getContext('2d')?.putImageData(src, 0, 0);
    from = imageDataCanvas;
  } else {
    from = src;
  }
  ctx.imageSmoothingEnabled = true;
  ctx.imageSmoothingQuality = 'high';
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, dw, dh);
  ctx.drawImage(from, sx, sy, sw, sh, 0, 0, dw, dh);
  return canvas;
}

/**
 * Gives the page a turn (input, painting, its timers): `send` resolves
 * without a new task, so the up to 2 × `MAX_RUNS` runs of one image would
 * otherwise hold the main thread for a second or more in one piece. A plain
 * timer, not `scheduler.yield()`, whose continuations run ahead of the
 * page's own timers (a recording's countdown starved behind them).
 */
function yieldToPage(): Promise<void> {
  return new Promise((r) => setTimeout(r, 0));
}

/**
 * One run of Face Mesh on `input`: its landmarks mapped to source pixels by
 * x_src = ox + nx · sw (y alike), or null when it finds no face.
 */
async function runOnce(
  st: State,
  input: TexImageSource,
  ox: number,
  oy: number,
  sw: number,
  sh: number,
): Promise<Float32Array | null> {
  await yieldToPage();
  let results: Results | null = null;
  st.pending = (r) => {
    results = r;
  };
  try {
    // Face Mesh's types list DOM elements only; it uploads any TexImageSource with width/height.
    await st.mesh.send({ image: input as unknown as HTMLCanvasElement });
  } finally {
    st.pending = null;
  }
  // The listener runs inside send(); no call means no result (taken as no face).
  const faces = results ? (results as Results).multiFaceLandmarks : undefined;
  const face = faces && faces[0];
  if (!face || face.length < MIN_LANDMARKS) return null;
  const out = new Float32Array(face.length * LANDMARK_STRIDE);
  for (let i = 0; i < face.length; i++) {
    out[i * LANDMARK_STRIDE] = ox + face[i].x * sw;
    out[i * LANDMARK_STRIDE + 1] = oy + face[i].y * sh;
    // Face Mesh's z is in roughly the scale of its normalized x.
    out[i * LANDMARK_STRIDE + 2] = face[i].z * sw;
  }
  return out;
}

/**
 * Makes Face Mesh forget the face it tracks, so that the next run searches
 * the whole image: a black frame, on which the tracked region holds no face.
 * (`FaceMesh.reset()` does the same but restarts the graph, about 1.5 s.)
 */
async function forget(st: State): Promise<void> {
  blankCanvas ??= document.createElement('canvas');
  if (blankCanvas.width !== 64) {
    blankCanvas.width = 64;
    blankCanvas.height = 64;
    const ctx = blankCanvas.getContext('2d');
    if (ctx) {
      ctx.fillStyle = '#000';
      ctx.fillRect(0, 0, 64, 64);
    }
  }
  await runOnce(st, blankCanvas, 0, 0, 64, 64);
}

/** Bounding box [x0, y0, x1, y1] of the landmarks. */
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

/** Largest distance between the 26 mouth points mapped from two landmark sets. */
function maxMove(a: Float32Array, b: Float32Array): number {
  const pa = mapLandmarks(a);
  const pb = mapLandmarks(b);
  let m = 0;
  for (let i = 0; i < pa.length; i += 2) {
    m = Math.max(m, Math.hypot(pa[i] - pb[i], pa[i + 1] - pb[i + 1]));
  }
  return m;
}

/**
 * Runs Face Mesh on `input` (which shows the source region `ox, oy, sw, sh`)
 * until its landmarks settle (see `MAX_RUNS`); `fresh` first makes it
 * search the whole input anew. Null when no face is found.
 */
async function settle(
  st: State,
  input: TexImageSource,
  ox: number,
  oy: number,
  sw: number,
  sh: number,
  fresh: boolean,
): Promise<Float32Array | null> {
  if (fresh) await forget(st);
  let cur = await runOnce(st, input, ox, oy, sw, sh);
  for (let run = 1; cur && run < st.options.maxRuns; run++) {
    const next = await runOnce(st, input, ox, oy, sw, sh);
    if (!next || next.length !== cur.length) break;
    const moved = maxMove(cur, next);
    cur = next;
    if (moved <= SETTLED_PX) break;
  }
  return cur;
}

/** Face Mesh landmarks of the face in `src` (source pixels), or null. */
async function findLandmarks(
  st: State,
  src: DetectSource,
  w: number,
  h: number,
  track: boolean,
): Promise<Float32Array | null> {
  const k = Math.min(1, SEARCH_SIDE / Math.max(w, h));
  let input: TexImageSource = src as TexImageSource;
  if (k < 1) {
    searchCanvas ??= document.createElement('canvas');
    input = draw(searchCanvas, src, 0, 0, w, h, Math.max(1, Math.round(w * k)), Math.max(1, Math.round(h * k)));
  }
  const size = `${w}x${h}`;
  // A tracked video frame runs once, as Face Mesh on a video does.
  const first =
    track && st.tracked === size ? await runOnce(st, input, 0, 0, w, h) : await settle(st, input, 0, 0, w, h, true);
  st.tracked = first ? size : null;
  if (!first) return null;
  const [x0, y0, x1, y1] = bbox(first);
  const face = Math.max(x1 - x0, y1 - y0);
  if (k >= 1 || face * k >= DETAIL_SIDE) return first;
  // Second pass: a square crop around the face, from the source's own pixels.
  const side = Math.round(face * CROP_FACTOR);
  const cx = (x0 + x1) / 2;
  const cy = (y0 + y1) / 2;
  const sx = Math.round(cx - side / 2);
  const sy = Math.round(cy - side / 2);
  const out = Math.min(side, DETAIL_SIDE * CROP_FACTOR);
  cropCanvas ??= document.createElement('canvas');
  const crop = draw(cropCanvas, src, sx, sy, side, side, out, out);
  const second = await settle(st, crop, sx, sy, side, side, true);
  // The tracker now follows the crop: a `track` call that follows searches anew.
  st.tracked = null;
  return second ?? first;
}

/**
 * Finds the face in `source` and proposes the 26 mouth points.
 * Resolves to null when no face is found (fall back to the manual box);
 * rejects with `DetectorUnavailableError` when the detector cannot run here.
 * Calls are queued: one image at a time.
 */
export function detectMouthPoints(source: DetectSource, options: DetectOptions = {}): Promise<MouthDetection | null> {
  const run = async (): Promise<MouthDetection | null> => {
    if (!state) {
      state = create({ refineLandmarks: false, maxRuns: MAX_RUNS });
      state.catch(() => {
        state = null;
      });
    }
    const st = await state;
    const w = source.width;
    const h = source.height;
    if (!(w > 0 && h > 0)) return null;
    let landmarks: Float32Array | null;
    try {
      landmarks = await findLandmarks(st, source, w, h, options.track ?? false);
    } catch (e) {
      // A failed run (a wasm abort, a lost WebGL context) leaves the graph
      // unusable: drop it, so that the next call starts a new one.
      if (state) state = null;
      st.mesh.close().catch(() => undefined);
      throw new DetectorUnavailableError(`the face detector failed: ${e instanceof Error ? e.message : String(e)}`);
    }
    if (!landmarks) return null;
    let points = mapLandmarks(landmarks);
    const score = plausibility(points, landmarks, w, h);
    if (options.symmetrize) points = options.symmetrize(points);
    return { points, landmarks, score };
  };
  const p = queue.then(run, run);
  queue = p.catch(() => undefined);
  return p;
}
