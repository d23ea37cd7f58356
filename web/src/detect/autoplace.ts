/**
 * The page's side of automatic first placement: loads the
 * detector (`./detect`, MediaPipe Face Mesh, main thread only) on first use,
 * as its own chunk, and turns its answers into one of three outcomes the
 * page reports. The detector's own files (about 10 MB) come from the app's
 * origin; nothing here runs in a worker.
 */
import type { DetectSource } from './index';

export type { DetectSource };

export type Placement =
  | {
      kind: 'found';
      points: Float32Array;
      ms: number;
      /** detect/mapping.ts `plausibility`, in [0, 1]. */
      score: number;
      /** Smaller over larger nose-to-eye-corner distance: 1 for a frontal face, lower when it is turned. */
      frontality: number;
    }
  | { kind: 'none'; ms: number }
  | { kind: 'unavailable'; reason: string }
  /** `wanted()` said no once the detector was up: nothing was run. */
  | { kind: 'stale' };

type DetectModule = typeof import('./index');

let mod: Promise<DetectModule> | null = null;

function detector(): Promise<DetectModule> {
  if (!mod) {
    mod = import('./index');
    mod.catch(() => (mod = null));
  }
  return mod;
}

/** Starts loading the detector (e.g. while the user picks a file); errors surface at the next `placePoints`. */
export function warmDetector(): void {
  detector()
    .then((m) => m.initDetector())
    .catch(() => undefined);
}

/**
 * Finds the face in `source` and proposes the 26 points (52 numbers, in the
 * engine's `NAMES` order, source pixels; not symmetrized). `wanted` is asked
 * once the detector is loaded (loading takes seconds the first time): when
 * the answer is no longer wanted, nothing runs.
 */
export async function placePoints(source: DetectSource, wanted: () => boolean = () => true): Promise<Placement> {
  let m: DetectModule;
  try {
    m = await detector();
  } catch (e) {
    return { kind: 'unavailable', reason: `the face detector could not be loaded (${text(e)})` };
  }
  try {
    await m.initDetector();
    if (!wanted()) return { kind: 'stale' };
    const t0 = performance.now();
    const r = await m.detectMouthPoints(source);
    const ms = performance.now() - t0;
    if (!r) return { kind: 'none', ms };
    if (!r.points.every(Number.isFinite)) return { kind: 'none', ms };
    return { kind: 'found', points: r.points, score: r.score, frontality: frontality(r.landmarks, m), ms };
  } catch (e) {
    if (e instanceof m.DetectorUnavailableError) return { kind: 'unavailable', reason: e.message };
    return { kind: 'unavailable', reason: `the face detector failed (${text(e)})` };
  }
}

function frontality(l: Float32Array, m: DetectModule): number {
  const at = (i: number) => [l[i * m.LANDMARK_STRIDE], l[i * m.LANDMARK_STRIDE + 1]];
  const [nx, ny] = at(m.ANCHORS.nose);
  const [lx, ly] = at(m.ANCHORS.eyeL);
  const [rx, ry] = at(m.ANCHORS.eyeR);
  const dl = Math.hypot(nx - lx, ny - ly);
  const dr = Math.hypot(nx - rx, ny - ry);
  const f = Math.max(dl, dr) > 0 ? Math.min(dl, dr) / Math.max(dl, dr) : 0;
  return Number.isFinite(f) ? f : 0;
}

function text(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}
