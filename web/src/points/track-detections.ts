/**
 * The face detector's answers along a tracking job (points/track-video.ts): made
 * once per frame and kept (82 numbers a frame), so that the second pass through
 * a gap between key frames reuses the first's.
 *
 * The detector runs on every frame: on every other frame only, with the frames
 * between given the mean of their neighbours' detections, it took half the time
 * but its own results drifted from Face Mesh's run on every frame (d10: 0.87 px
 * from the reference instead of 0.37 on the frames it saw; guided tracking 1.44
 * px mean instead of 0.69), since Face Mesh's landmarks depend on the face
 * region it takes from the frame before.
 */
import type { FrameDetector } from '../detect/frame-detector';
import { RIGID_NUMBERS } from '../detect/mapping';
import type { TrackKey } from '../workers/job-protocol';

export interface Detection {
  points: Float32Array;
  rigid: Float32Array;
  /** A key frame's one-shot points (before settling). */
  first?: Float32Array;
}

/** The detector's answer for each frame, made once (NaN: no face). */
export class Detections {
  private pts: Float32Array;
  private rigid: Float32Array;
  /** 0: not asked yet, 1: a face, 2: none. */
  private seen: Uint8Array;
  /** The detector follows no face: its next call searches the whole frame. */
  private fresh = true;

  constructor(
    readonly detector: FrameDetector | null,
    n: number,
    private w: number,
    private h: number,
  ) {
    this.pts = new Float32Array(n * 52);
    this.rigid = new Float32Array(n * RIGID_NUMBERS);
    this.seen = new Uint8Array(n);
  }

  /** A new pass starts (another key, or the other direction). */
  restart(): void {
    this.fresh = true;
  }

  found(i: number): boolean {
    return this.seen[i] === 1;
  }

  private view(i: number): Detection {
    return {
      points: this.pts.subarray(i * 52, i * 52 + 52),
      rigid: this.rigid.subarray(i * RIGID_NUMBERS, (i + 1) * RIGID_NUMBERS),
    };
  }

  /** Frame `i`'s detection: the one kept, else the detector's (following the face from its last call). */
  async at(i: number, rgba: Uint8Array, settle = 0): Promise<Detection | null> {
    if (!this.detector) return null;
    let first: Float32Array | undefined;
    if (!this.seen[i]) {
      const r = await this.detector.detect(rgba, this.w, this.h, { track: !this.fresh, settle });
      first = r?.firstPoints;
      this.fresh = !r;
      this.seen[i] = r ? 1 : 2;
      if (r) {
        this.pts.set(r.points, i * 52);
        this.rigid.set(r.rigid, i * RIGID_NUMBERS);
      }
    } else {
      this.fresh = true; // the detector did not see this frame: it no longer follows the face
    }
    return this.seen[i] === 1 ? { ...this.view(i), first } : null;
  }
}

/** Mean distance between two sets of 26 points. */
export function meanDistance(a: Float32Array, b: Float32Array): number {
  let s = 0;
  for (let i = 0; i < 52; i += 2) s += Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1]);
  return s / 26;
}

/**
 * The detection a key's tracker measures the user's offset from (the engine keeps that offset on
 * every frame): of the one-shot and the settled result, the one nearer to the key's points, i.e.
 * the one they were most likely placed from (the page places them settled; a reference made by
 * Face Mesh on a video starts one-shot), so that points taken as placed keep no offset.
 */
export function keyReference(key: TrackKey, d: Detection | null): Detection | null {
  if (!d?.first) return d;
  return meanDistance(d.first, key.points) < meanDistance(d.points, key.points) ? { ...d, points: d.first } : d;
}
