/** Points worker: the engine's point-model functions for the editors (small, quick calls). */
import { serve } from './bridge';
import { fillPoints, fitTemplateToBox, loadEngine, pointModel, pointProblems, symmetrize } from './engine';

serve({
  async model() {
    await loadEngine();
    return { model: pointModel() };
  },
  async fit(a: { x0: number; y0: number; x1: number; y1: number }) {
    await loadEngine();
    return fitTemplateToBox(a.x0, a.y0, a.x1, a.y1);
  },
  async fill(a: { names: string[]; xy: Float32Array }) {
    await loadEngine();
    return fillPoints(a.names, a.xy);
  },
  async symmetrize(a: { xy: Float32Array }) {
    await loadEngine();
    return symmetrize(a.xy);
  },
  async problems(a: { xy: Float32Array; width: number; height: number }) {
    await loadEngine();
    return pointProblems(a.xy, a.width, a.height);
  },
});
