/** Points worker: the engine's point-model functions for the editors (points-protocol.ts). */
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
import type { PointsApi } from './points-protocol';
import { serve } from './serve';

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
