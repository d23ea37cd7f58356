/**
 * The tracks of one tracking job as they are written (points/track-video.ts):
 * the key frames' own points, each tracked frame's engine step, blends of the
 * two passes through a gap between keys, repeats for undecodable frames.
 * Frames outside the tracked range stay NaN (points) and 0 (the rest).
 */
import { fapu, type TrackMode, type TrackStep } from '../workers/engine';
import type { TrackOutput, TrackStages } from '../workers/job-protocol';

/** A head similarity [a, b, tx, ty] (see `TrackStep.head`). */
export type Head = ArrayLike<number>;

export const IDENTITY: Head = [1, 0, 0, 0];

/** `s ∘ h`: `h` (reference → key) followed by `s` (key → frame); as complex numbers z′ = (a + ib)·z + t. */
export function compose(s: Head, h: Head): number[] {
  const [a1, b1, x1, y1] = [s[0], s[1], s[2], s[3]];
  const [a0, b0, x0, y0] = [h[0], h[1], h[2], h[3]];
  return [a1 * a0 - b1 * b0, a1 * b0 + b1 * a0, a1 * x0 - b1 * y0 + x1, b1 * x0 + a1 * y0 + y1];
}

export class TrackWriter {
  readonly o: Omit<TrackOutput, 'mode' | 'detectorProblem' | 'stages'>;
  headFollowed = false;
  private got: Uint8Array;

  constructor(
    readonly n: number,
    readonly width: number,
    readonly height: number,
    range: [number, number],
  ) {
    this.o = {
      points: new Float32Array(n * 52).fill(Number.NaN),
      head: new Float32Array(n * 4),
      states: new Uint8Array(n),
      closed: new Uint8Array(n),
      changed: new Uint8Array(n),
      mw0: new Float32Array(n),
      mh0: new Float32Array(n),
      confidence: new Float32Array(n),
      found: new Uint8Array(n),
      reacquired: 0,
      decoded: 0,
      range,
      guidedFrames: 0,
      guideRejected: 0,
      headFollowed: false,
    };
    this.got = new Uint8Array(n);
  }

  /** A key frame: its own points, full confidence. `found`: the detector's answer there (null: it did not run). */
  key(i: number, points: Float32Array, head: Head, found: boolean | null): void {
    const o = this.o;
    o.points.set(points, i * 52);
    o.head.set(Array.from(head), i * 4);
    o.states[i] = 0;
    o.mw0[i] = fapu.mw0(points);
    o.mh0[i] = fapu.mh0(points);
    o.confidence[i] = 1;
    o.found[i] = found ? 1 : 0;
    this.got[i] = 1;
  }

  /**
   * A tracked frame; `weight` < 1 blends it with the other pass through the same gap,
   * written before (weight 1 − `weight` for that one). `head`: reference → this frame.
   */
  put(
    i: number,
    r: Omit<TrackStep, 'confidence'>,
    head: Head,
    confidence: number,
    found: boolean | null,
    weight: number,
  ): void {
    const o = this.o;
    const w = Math.max(0, Math.min(1, weight));
    const mix = (arr: Float32Array, at: number, v: number) => {
      arr[at] = w >= 1 ? v : (1 - w) * arr[at] + w * v;
    };
    for (let k = 0; k < 52; k++) mix(o.points, i * 52 + k, r.points[k]);
    for (let k = 0; k < 4; k++) mix(o.head, i * 4 + k, head[k]);
    mix(o.mw0, i, r.mw0);
    mix(o.mh0, i, r.mh0);
    mix(o.confidence, i, confidence);
    if (w >= 0.5) {
      o.states[i] = r.state === 'closing' ? 1 : 0;
      o.closed[i] = r.closed.reduce((bits, c, k) => bits | (Number(c) << k), 0); // bit k: shape S(k+1)
      o.changed[i] = r.changed ? 1 : 0;
    }
    o.found[i] = found ? 1 : 0;
    if (r.guide === 'used' || r.guide === 'reacquired') o.guidedFrames++;
    else if (r.guide === 'rejected') o.guideRejected++;
    if (r.guide === 'reacquired') o.reacquired++;
    this.got[i] = 1;
  }

  /** A frame listed but not decodable: frame `from`'s tracks again. */
  repeat(i: number, from: number): void {
    const o = this.o;
    if (from < 0 || from >= this.n) return;
    o.points.copyWithin(i * 52, from * 52, from * 52 + 52);
    o.head.copyWithin(i * 4, from * 4, from * 4 + 4);
    o.states[i] = o.states[from];
    o.mw0[i] = o.mw0[from];
    o.mh0[i] = o.mh0[from];
    o.confidence[i] = 0;
  }

  finish(mode: TrackMode, detectorProblem: string | null, stages: TrackStages): TrackOutput {
    const [lo, hi] = this.o.range;
    let decoded = 0;
    for (let i = lo; i < hi; i++) decoded += this.got[i];
    return { ...this.o, decoded, headFollowed: this.headFollowed, mode, detectorProblem, stages };
  }
}
