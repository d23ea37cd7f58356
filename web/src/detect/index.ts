/**
 * Automatic placement of the 26 mouth points on a single image (the
 * thesis's future work, §6.2): the face detector of `frame-detector.ts`
 * (MediaPipe Face Mesh on TensorFlow.js's wasm backend, no DOM: the page runs
 * it in the points worker), its landmarks mapped to the thesis's points by
 * `mapping.ts`. One detector per realm, loaded on first use or by
 * `initDetector`; calls are queued, one image at a time.
 *
 * A still image is searched anew, then the landmarks settle: each further
 * run takes its face region from the landmarks of the run before, as Face
 * Mesh does along a video (the region BlazeFace's box gives is poor on a
 * wide-open mouth), until no mouth point moves more than 0.25 px, at most
 * `maxRuns` runs in all.
 */
import { createFrameDetector, DetectorUnavailableError, type FrameDetector } from './frame-detector';

export { DetectorUnavailableError } from './frame-detector';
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
  /** Plausibility in [0, 1] (see `plausibility` in mapping.ts). */
  score: number;
}

/** RGBA pixels (an `ImageData` or the like), or an image the realm can draw on an `OffscreenCanvas`. */
export type DetectSource =
  { data: Uint8Array | Uint8ClampedArray; width: number; height: number } | ImageBitmap | OffscreenCanvas;

export interface DetectorOptions {
  /** Most Face Mesh runs per image (1: its one-shot result). Default `MAX_RUNS`. */
  maxRuns?: number;
}

export interface DetectOptions {
  /**
   * The source is the next frame of the same video as the previous call: the
   * face is followed from there, one run. Default false: a new image.
   */
  track?: boolean;
  /** Applied to the 52 numbers before they are returned, e.g. the engine's symmetry adjustment (§4.2.2). */
  symmetrize?: (points: Float32Array) => Float32Array;
}

/** Runs per still image (measured on the fixture photos: 2–4 settle). */
const MAX_RUNS = 6;

let detector: Promise<FrameDetector> | null = null;
let maxRuns = MAX_RUNS;
let queue: Promise<unknown> = Promise.resolve();

function loaded(): Promise<FrameDetector> {
  if (!detector) {
    detector = createFrameDetector().then(async (d) => {
      await d.warm();
      return d;
    });
    detector.catch(() => (detector = null));
  }
  return detector;
}

/** Loads the detector (about 3 MB from the app's origin, once); call it early to hide the load time. */
export async function initDetector(options: DetectorOptions = {}): Promise<void> {
  maxRuns = Math.max(1, Math.round(options.maxRuns ?? MAX_RUNS));
  await loaded();
}

/** Frees the detector. */
export async function disposeDetector(): Promise<void> {
  const d = detector;
  detector = null;
  (await d?.catch(() => null))?.dispose();
}

function pixels(src: DetectSource): { data: Uint8Array | Uint8ClampedArray; width: number; height: number } {
  if ('data' in src) return src;
  if (typeof OffscreenCanvas === 'undefined')
    throw new DetectorUnavailableError('no OffscreenCanvas to read the image');
  const c = new OffscreenCanvas(src.width, src.height);
  const ctx = c.getContext('2d', { willReadFrequently: true });
  if (!ctx) throw new DetectorUnavailableError('no 2D canvas to read the image');
  ctx.drawImage(src, 0, 0);
  return ctx.getImageData(0, 0, src.width, src.height);
}

/**
 * Finds the face in `source` and proposes the 26 mouth points. Resolves to
 * null when no face is found; rejects with `DetectorUnavailableError` when
 * the detector cannot run here.
 */
export function detectMouthPoints(source: DetectSource, options: DetectOptions = {}): Promise<MouthDetection | null> {
  const run = async (): Promise<MouthDetection | null> => {
    const d = await loaded();
    const { data, width, height } = pixels(source);
    const r = await d.detect(data, width, height, {
      track: options.track ?? false,
      settle: options.track ? 0 : maxRuns - 1,
    });
    if (!r) return null;
    const points = options.symmetrize ? options.symmetrize(r.points) : r.points;
    return { points, landmarks: r.landmarks, score: r.score };
  };
  const p = queue.then(run, run);
  queue = p.catch(() => undefined);
  return p;
}
