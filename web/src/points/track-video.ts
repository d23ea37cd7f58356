/**
 * Tracking in the job worker (thesis ch. 3), in one pass per direction: each
 * decoded frame goes to the face detector (`guided` mode: detect/frame-detector.ts,
 * following the face from frame to frame) and then to the engine's NCC
 * tracker, which the detection anchors. Only the points per frame are kept.
 *
 * From each key frame (the reference frame is the first) a tracker starts on
 * that frame's image and points: backward from the first key to frame 0,
 * forward from the last to the end, and through each gap between two keys
 * both ways, blended by the position in the gap. Backward passes decode in
 * blocks (decoding only runs forward). Each frame's detection is made once
 * and kept (82 numbers), so a gap's second pass reuses the first's.
 */
import { createTracker, loadEngine, type EngineTracker, type TrackStep } from '../workers/engine';
import { createFrameDetector, DetectorUnavailableError, type FrameDetector } from '../detect/frame-detector';
import { RIGID_NUMBERS } from '../detect/mapping';
import { decodeAhead, FrameReader, FrameSource, probeVideo } from '../media/video-io';
import { transferring, type JobContext } from '../workers/serve';
import type { TrackArgs, TrackKey, TrackOutput } from '../workers/job-protocol';
import { TrackWriter, compose, IDENTITY, type Head } from './track-output';

const BLOCK = 24; // frames held at once while tracking backwards
const DECODE_AHEAD = 4;

/** What the engine may report beyond the fields of this build's `TrackStep`. */
type Step = TrackStep & { confidence?: number; reacquired?: boolean };

interface Detection {
  points: Float32Array;
  rigid: Float32Array;
}

/** The detector's answer for each frame, made once (NaN: no face). */
class Detections {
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

  async at(i: number, rgba: Uint8Array, settle = 0): Promise<Detection | null> {
    if (!this.detector) return null;
    if (!this.seen[i]) {
      const r = await this.detector.detect(rgba, this.w, this.h, { track: !this.fresh, settle });
      this.fresh = !r;
      this.seen[i] = r ? 1 : 2;
      if (r) {
        this.pts.set(r.points, i * 52);
        this.rigid.set(r.rigid, i * RIGID_NUMBERS);
      }
    } else {
      this.fresh = true; // the detector did not see this frame: it no longer follows the face
    }
    if (this.seen[i] !== 1) return null;
    return {
      points: this.pts.subarray(i * 52, i * 52 + 52),
      rigid: this.rigid.subarray(i * RIGID_NUMBERS, (i + 1) * RIGID_NUMBERS),
    };
  }
}

/** Time spent per stage (ms, summed) and frames tracked. */
class Stages {
  decode = 0;
  detect = 0;
  track = 0;
  frames = 0;
  private t = performance.now();
  /** Adds the time since the last mark to `stage`. */
  mark(stage: 'decode' | 'detect' | 'track'): void {
    const now = performance.now();
    this[stage] += now - this.t;
    this.t = now;
  }
  perFrame() {
    const k = 1 / Math.max(1, this.frames);
    return { decode: this.decode * k, detect: this.detect * k, track: this.track * k };
  }
}

/** Sorted keys with distinct indices inside the clip; the reference alone when there are none. */
function keysOf(a: TrackArgs, n: number): TrackKey[] {
  const given = a.keys?.length ? a.keys : [{ index: a.refIndex, points: a.refPoints }];
  const keys: TrackKey[] = [];
  for (const k of given) {
    const index = Math.max(0, Math.min(n - 1, Math.round(k.index)));
    if (k.points.length !== 52) throw new Error(`key frame ${index} has ${k.points.length} numbers, not 52`);
    if (!keys.length || keys[keys.length - 1].index < index) keys.push({ index, points: k.points });
  }
  keys.sort((x, y) => x.index - y.index);
  return keys;
}

export async function trackVideo(a: TrackArgs, ctx: Pick<JobContext, 'progress'>) {
  await loadEngine();
  const v = await probeVideo(a.file);
  try {
    const { width: w, height: h, frameCount: n } = v.info;
    const keys = keysOf(a, n);
    const lo = Math.max(0, Math.min(n, a.range?.[0] ?? 0));
    const hi = Math.max(lo, Math.min(n, a.range?.[1] ?? n));
    let mode = a.mode;
    let detectorProblem: string | null = null;
    let detector: FrameDetector | null = null;
    if (mode === 'guided') {
      try {
        detector = await createFrameDetector();
      } catch (e) {
        if (!(e instanceof DetectorUnavailableError)) throw e;
        mode = 'robust';
        detectorProblem = e.message;
      }
    }
    const dets = new Detections(detector, n, w, h);
    const out = new TrackWriter(n, w, h, [lo, hi]);
    const reader = new FrameReader(w, h);
    const frames = new FrameSource(v);
    const decodeOne = async (i: number): Promise<Uint8Array> => {
      const s = await frames.frame(i);
      if (!s) throw new Error(`key frame ${i} could not be decoded`);
      try {
        return reader.rgba(s).slice();
      } finally {
        s.close();
      }
    };

    // The passes: [key, last frame tracked (inclusive), direction, blended?].
    const passes: { key: number; to: number; dir: 1 | -1; blend: boolean }[] = [];
    const first = keys[0].index;
    const last = keys[keys.length - 1].index;
    if (lo < first) passes.push({ key: 0, to: lo, dir: -1, blend: false });
    for (let j = 0; j + 1 < keys.length; j++) {
      const [ka, kb] = [keys[j].index, keys[j + 1].index];
      if (kb - ka < 2 || hi <= ka + 1 || lo >= kb) continue;
      passes.push({ key: j, to: Math.min(kb - 1, hi - 1), dir: 1, blend: false });
      passes.push({ key: j + 1, to: Math.max(ka + 1, lo), dir: -1, blend: true });
    }
    if (hi > last + 1) passes.push({ key: keys.length - 1, to: hi - 1, dir: 1, blend: false });
    const total = passes.reduce((s, p) => s + Math.abs(p.to - keys[p.key].index), 0) + keys.length;
    let done = 0;
    const tick = () => {
      done++;
      if (done % 4 === 0 || done === total) ctx.progress(done, total);
    };

    // Each key: its detection, and the head's similarity reference → key (`heads`).
    const guideOf = (d: Detection | null) =>
      mode === 'guided'
        ? { reference: d?.points ?? new Float32Array(0), gain: a.guideGain, headReference: d?.rigid }
        : undefined;
    const heads: Head[] = [];
    let probe: EngineTracker | null = null;
    for (const [j, k] of keys.entries()) {
      const rgba = await decodeOne(k.index);
      dets.restart();
      const d = await dets.at(k.index, rgba, 3);
      if (j === 0) {
        if (keys.length > 1) probe = createTracker(rgba, w, h, k.points, mode, a.edge, guideOf(d));
        heads.push(IDENTITY);
      } else {
        // The head at this key as the first key's tracker measures it (landmarks, or NCC in `stabilized`).
        heads.push(probe ? (probe.track(rgba, d?.points, d?.rigid).head as Head) : IDENTITY);
      }
      out.key(k.index, k.points, heads[j], dets.detector ? dets.found(k.index) : null);
      tick();
    }
    probe?.free();

    const time = new Stages();
    const detectAt = async (i: number, rgba: Uint8Array) => {
      time.mark('decode');
      const d = await dets.at(i, rgba);
      time.mark('detect');
      return d;
    };
    const step = (i: number, t: EngineTracker, rgba: Uint8Array, d: Detection | null, head: Head, weight: number) => {
      const r = t.track(rgba, d?.points, d?.rigid) as Step;
      time.mark('track');
      time.frames++;
      const found = dets.detector ? dets.found(i) : null;
      const confidence = r.confidence ?? (found === false ? 0.5 : 1);
      out.put(i, r, compose(r.head, head), confidence, found, weight, r.reacquired === true);
    };

    for (const p of passes) {
      const k = keys[p.key];
      const gapFrom = p.dir === 1 ? k.index : keys[p.key - 1]?.index;
      const weight = (i: number) => (p.blend ? (i - gapFrom) / (k.index - gapFrom) : 1);
      const head = heads[p.key];
      dets.restart();
      if (p.dir === 1) {
        let t: EngineTracker | null = null;
        let i = k.index;
        for await (const { index, sample } of decodeAhead(frames.frames(k.index, p.to + 1), DECODE_AHEAD)) {
          try {
            const rgba = reader.rgba(sample);
            i = index;
            const d = await detectAt(index, rgba);
            if (!t) {
              t = createTracker(rgba.slice(), w, h, k.points, mode, a.edge, guideOf(d));
              if (p.key === 0) out.headFollowed = t.headFollowed;
            } else {
              step(index, t, rgba, d, head, weight(index));
              tick();
            }
          } finally {
            sample.close();
          }
        }
        t?.free();
        if (!t) throw new Error(`the key frame ${k.index} could not be decoded`);
        for (i++; i <= p.to; i++, tick()) out.repeat(i, i - 1); // listed but not decodable
      } else {
        const keyRgba = await decodeOne(k.index);
        const t = createTracker(keyRgba, w, h, k.points, mode, a.edge, guideOf(await dets.at(k.index, keyRgba)));
        if (p.key === 0) out.headFollowed = t.headFollowed;
        time.mark('decode');
        for (let end = k.index; end > p.to;) {
          const start = Math.max(p.to, end - BLOCK);
          const block: Uint8Array[] = [];
          for await (const { index, sample } of frames.frames(start, end)) {
            try {
              block[index - start] = reader.rgba(sample).slice();
            } finally {
              sample.close();
            }
          }
          for (let i = end - 1; i >= start; i--, tick()) {
            const rgba = block[i - start];
            if (rgba) step(i, t, rgba, await detectAt(i, rgba), head, weight(i));
            else out.repeat(i, i + 1);
          }
          end = start;
        }
        t.free();
      }
    }
    const o: TrackOutput = out.finish(mode, detectorProblem, time.perFrame());
    detector?.dispose();
    return transferring(o, [
      o.points.buffer,
      o.head.buffer,
      o.states.buffer,
      o.closed.buffer,
      o.changed.buffer,
      o.mw0.buffer,
      o.mh0.buffer,
      o.confidence.buffer,
      o.found.buffer,
    ]);
  } finally {
    v.input.dispose();
  }
}
