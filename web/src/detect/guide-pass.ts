/**
 * Detector-guided tracking, first pass (the engine's `guide` module,
 * thesis §6.2 (1)): the face detector (`./detect`, MediaPipe Face Mesh, main
 * thread only) on every frame of the video model, in order, following the
 * face from one frame to the next (one Face Mesh run a frame). The job
 * worker's tracker then pulls its NCC points towards these, frame by frame.
 *
 * Streams: one decoded frame at a time; what is kept is 52 numbers a frame
 * for the mouth and 30 for the head's rigid landmarks (`RIGID`; NaN where no
 * face was found), 328 bytes, 3 MB for 5 minutes at 30 fps.
 * Each frame holds the main thread for one Face Mesh run (here, in headless
 * Chromium with software WebGL, 0.13–0.2 s a frame with decoding); the page
 * gets a turn between frames.
 */
import { CancelledError } from '../workers/bridge';
import { RIGID_NUMBERS } from './mapping';
import { FrameSource, probeVideo } from '../media/video-io';

/**
 * Frames larger than this are drawn scaled down, at one size for the whole
 * clip: Face Mesh keeps following the face (a frame larger than the
 * detector's search side would be searched anew, with a second pass on a
 * crop, 5–18 runs instead of one).
 */
const MAX_SIDE = 640;

export interface GuidePass {
  /**
   * `points`: n × 52 numbers, the 26 mouth points; `rigid`: n × `RIGID_NUMBERS`, the head's rigid
   * landmarks (x, y pairs); image pixels of the video model, NaN for frames without a face.
   */
  readonly result: Promise<{ points: Float32Array; rigid: Float32Array; found: number }>;
  /** Stops after the current frame; `result` rejects with `CancelledError`. */
  terminate(): void;
}

/** Thrown when the detector cannot run in this browser (no WebGL, files missing). */
export class GuideUnavailableError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'GuideUnavailableError';
  }
}

export function detectEveryFrame(file: Blob, onProgress: (done: number, total: number) => void): GuidePass {
  let stopped = false;
  const result = (async () => {
    let detect: typeof import('./index');
    try {
      detect = await import('./index');
      await detect.initDetector();
    } catch (e) {
      throw new GuideUnavailableError(e instanceof Error ? e.message : String(e));
    }
    if (stopped) throw new CancelledError();
    const v = await probeVideo(file);
    try {
      const { width: w, height: h, frameCount: n } = v.info;
      const k = Math.min(1, MAX_SIDE / Math.max(w, h));
      const canvas = document.createElement('canvas');
      canvas.width = Math.max(1, Math.round(w * k));
      canvas.height = Math.max(1, Math.round(h * k));
      const ctx = canvas.getContext('2d');
      if (!ctx) throw new GuideUnavailableError('no 2D canvas to prepare the frames');
      ctx.imageSmoothingEnabled = true;
      ctx.imageSmoothingQuality = 'high';
      const sx = w / canvas.width;
      const sy = h / canvas.height;
      const points = new Float32Array(n * 52).fill(Number.NaN);
      const rigid = new Float32Array(n * RIGID_NUMBERS).fill(Number.NaN);
      let found = 0;
      let done = 0;
      for await (const { index, sample } of new FrameSource(v).frames(0)) {
        try {
          if (stopped) throw new CancelledError();
          sample.draw(ctx, 0, 0, canvas.width, canvas.height);
        } finally {
          sample.close();
        }
        let r;
        try {
          r = await detect.detectMouthPoints(canvas, { track: done > 0 });
        } catch (e) {
          if (e instanceof detect.DetectorUnavailableError) throw new GuideUnavailableError(e.message);
          throw e;
        }
        if (r && r.points.every(Number.isFinite)) {
          for (let j = 0; j < 52; j++) points[index * 52 + j] = r.points[j] * (j % 2 === 0 ? sx : sy);
          detect.rigidPoints(r.landmarks, rigid, index * RIGID_NUMBERS, sx, sy);
          found++;
        }
        done++;
        if (done % 2 === 0 || done === n) onProgress(done, n);
        if (stopped) throw new CancelledError();
      }
      return { points, rigid, found };
    } finally {
      v.input.dispose();
    }
  })();
  return {
    result,
    terminate: () => {
      stopped = true;
    },
  };
}
