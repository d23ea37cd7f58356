/** The points worker's protocol: the engine's point-model functions for the editors (small, quick calls). */
import type { PointModel } from './engine';

/** The engine's point model (names, partners, mid-line and its weights, groups, template, MW0/MH0 spans). */
export type PointModelInfo = PointModel;

export interface Box {
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

/** The face detector's answer on one image (`detect`). */
export type ImageDetection =
  | {
      kind: 'found';
      /** 52 numbers, the image's pixels, not symmetrized. */
      points: Float32Array;
      /** detect/mapping.ts `plausibility`, in [0, 1]. */
      score: number;
      /** Smaller over larger nose-to-eye-corner distance: 1 for a frontal face, lower when it is turned. */
      frontality: number;
      ms: number;
    }
  | { kind: 'none'; ms: number }
  | { kind: 'unavailable'; reason: string };

export type PointsApi = {
  model(a: void): { model: PointModelInfo };
  /** The template fitted to a box drawn around the lips (52 numbers). */
  fit(a: Box): Float32Array;
  /** The 26 points from some of them (the rest from the template). */
  fill(a: { names: string[]; xy: Float32Array }): Float32Array;
  symmetrize(a: { xy: Float32Array }): Float32Array;
  /** The points' problems, one a line (empty: none). */
  problems(a: { xy: Float32Array; width: number; height: number }): string;
  /** Loads the face detector (detect/index.ts) ahead of the first `detect`; ms it took. */
  warmDetector(a: void): number;
  /** The face detector on a still image (a photo, a reference frame), handed over. */
  detect(a: { image: ImageBitmap }): ImageDetection;
  /** The engine's `safeTrack` (compose-plan.ts): what to compose on each frame of a whole track. */
  safeTrack(a: {
    points: Float32Array;
    head: Float32Array;
    confidence: Float32Array;
    found: Uint8Array;
    fps: number;
    neutral: Float32Array;
  }): { points: Float32Array; held: Uint8Array; ranges: [number, number][] };
  /** Below this a frame's confidence is doubtful (the engine's `confidence::LOW`). */
  lowConfidence(a: void): number;
};
