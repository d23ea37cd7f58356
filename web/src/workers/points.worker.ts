/** Points worker: the engine's point-model functions and the face detector for the editors (points-protocol.ts). */
import { ANCHORS, detectMouthPoints, DetectorUnavailableError, initDetector, LANDMARK_STRIDE } from '../detect/index';
import {
  fillPoints,
  fitTemplateToBox,
  loadEngine,
  lowConfidence,
  pointModel,
  pointProblems,
  safeTrack,
  symmetrize,
} from './engine';
import type { ImageDetection, PointsApi } from './points-protocol';
import { serve } from './serve';

/** Smaller over larger nose-to-eye-corner distance (1: frontal). */
function frontality(l: Float32Array): number {
  const at = (i: number) => [l[i * LANDMARK_STRIDE], l[i * LANDMARK_STRIDE + 1]];
  const [nx, ny] = at(ANCHORS.nose);
  const [lx, ly] = at(ANCHORS.eyeL);
  const [rx, ry] = at(ANCHORS.eyeR);
  const dl = Math.hypot(nx - lx, ny - ly);
  const dr = Math.hypot(nx - rx, ny - ry);
  const f = Math.max(dl, dr) > 0 ? Math.min(dl, dr) / Math.max(dl, dr) : 0;
  return Number.isFinite(f) ? f : 0;
}

const text = (e: unknown) => (e instanceof Error ? e.message : String(e));

async function detect(image: ImageBitmap): Promise<ImageDetection> {
  try {
    await initDetector();
  } catch (e) {
    return { kind: 'unavailable', reason: `the face detector could not be loaded (${text(e)})` };
  }
  const t0 = performance.now();
  try {
    const r = await detectMouthPoints(image);
    const ms = performance.now() - t0;
    if (!r || !r.points.every(Number.isFinite)) return { kind: 'none', ms };
    return { kind: 'found', points: r.points, score: r.score, frontality: frontality(r.landmarks), ms };
  } catch (e) {
    if (e instanceof DetectorUnavailableError) return { kind: 'unavailable', reason: e.message };
    return { kind: 'unavailable', reason: `the face detector failed (${text(e)})` };
  } finally {
    image.close();
  }
}

serve<PointsApi>({
  async model() {
    await loadEngine();
    return { model: pointModel() };
  },
  async fit(a) {
    await loadEngine();
    return fitTemplateToBox(a.x0, a.y0, a.x1, a.y1);
  },
  async fill(a) {
    await loadEngine();
    return fillPoints(a.names, a.xy);
  },
  async symmetrize(a) {
    await loadEngine();
    return symmetrize(a.xy);
  },
  async problems(a) {
    await loadEngine();
    return pointProblems(a.xy, a.width, a.height);
  },
  async warmDetector() {
    const t0 = performance.now();
    await initDetector();
    return performance.now() - t0;
  },
  detect: (a) => detect(a.image),
  async safeTrack(a) {
    await loadEngine();
    const t = safeTrack(a.points, a.confidence, a.found, a.fps, a.neutral, a.head);
    return { points: t.points, held: t.held, ranges: t.ranges };
  },
  async lowConfidence() {
    await loadEngine();
    return lowConfidence();
  },
});
