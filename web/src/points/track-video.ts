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
 * and kept (track-detections.ts), so a gap's second pass reuses the first's.
 */
import type { VideoSample } from 'mediabunny';
import { createTracker, loadEngine, type EngineTracker, type TrackStep } from '../workers/engine';
import { createFrameDetector, DetectorUnavailableError, type FrameDetector } from '../detect/frame-detector';
import { decodeAhead, FrameCopier, FrameSource, probeVideo, type OpenVideo } from '../media/video-io';
import { transferring, type JobContext } from '../workers/serve';
import type { TrackArgs, TrackKey, TrackOutput } from '../workers/job-protocol';
import { Detections, keyReference, type Detection } from './track-detections';
import { TrackWriter, compose, IDENTITY, type Head } from './track-output';

const BLOCK = 24; // frames held at once while tracking backwards
const DECODE_AHEAD = 4;
/** Settling runs of the detector on a key frame (as detect/index.ts does on a still image). */
const KEY_SETTLE = 5;

/** A step of an engine build that may predate `TrackStep.confidence`. */
type Step = Omit<TrackStep, 'confidence'> & { confidence?: number };

/** One run of a tracker: from key `key` to frame `to` (inclusive) in direction `dir`; `blend`: the gap's second pass. */
interface Pass {
  key: number;
  to: number;
  dir: 1 | -1;
  blend: boolean;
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
  for (const k of [...given].sort((x, y) => x.index - y.index)) {
    const index = Math.max(0, Math.min(n - 1, Math.round(k.index)));
    if (k.points.length !== 52) throw new Error(`key frame ${index} has ${k.points.length} numbers, not 52`);
    if (!keys.length || keys[keys.length - 1].index < index) keys.push({ index, points: k.points });
  }
  return keys;
}

/** The passes that cover the frames of [lo, hi) from `keys`, in the order they must run. */
function planPasses(keys: TrackKey[], lo: number, hi: number): Pass[] {
  const passes: Pass[] = [];
  if (lo < keys[0].index) passes.push({ key: 0, to: lo, dir: -1, blend: false });
  for (let j = 0; j + 1 < keys.length; j++) {
    const [ka, kb] = [keys[j].index, keys[j + 1].index];
    if (kb - ka < 2 || hi <= ka + 1 || lo >= kb) continue;
    passes.push({ key: j, to: Math.min(kb - 1, hi - 1), dir: 1, blend: false });
    passes.push({ key: j + 1, to: Math.max(ka + 1, lo), dir: -1, blend: true });
  }
  const last = keys.length - 1;
  if (hi > keys[last].index + 1) passes.push({ key: last, to: hi - 1, dir: 1, blend: false });
  return passes;
}

/** The detector for `guided` mode, or why it cannot run (the job then tracks as `robust`). */
async function detectorFor(a: TrackArgs): Promise<{ detector: FrameDetector | null; problem: string | null }> {
  if (a.mode !== 'guided') return { detector: null, problem: null };
  try {
    return { detector: await createFrameDetector(), problem: null };
  } catch (e) {
    if (!(e instanceof DetectorUnavailableError)) throw e;
    return { detector: null, problem: e.message };
  }
}

export async function trackVideo(a: TrackArgs, ctx: Pick<JobContext, 'progress'>) {
  await loadEngine();
  const v = await probeVideo(a.file);
  try {
    const { detector, problem } = await detectorFor(a);
    const job = new TrackJob(a, v, detector, ctx);
    try {
      await job.run();
    } finally {
      detector?.dispose();
    }
    const o: TrackOutput = job.out.finish(job.mode, problem, job.time.perFrame());
    const buffers = [o.points, o.head, o.states, o.closed, o.changed, o.mw0, o.mh0, o.confidence, o.found];
    return transferring(
      o,
      buffers.map((b) => b.buffer),
    );
  } finally {
    v.input.dispose();
  }
}

class TrackJob {
  readonly w: number;
  readonly h: number;
  readonly keys: TrackKey[];
  readonly passes: Pass[];
  readonly out: TrackWriter;
  readonly time = new Stages();
  private dets: Detections;
  private frames: FrameSource;
  private copier: FrameCopier;
  /** The mode tracked in: `robust` when `guided` was asked for but the detector cannot run. */
  readonly mode: TrackArgs['mode'];
  /** Per key: the detection its tracker is guided from, and the head's similarity reference → key. */
  private keyDetections: (Detection | null)[] = [];
  private heads: Head[] = [];
  private done = 0;
  private total: number;

  constructor(
    private a: TrackArgs,
    v: OpenVideo,
    detector: FrameDetector | null,
    private ctx: Pick<JobContext, 'progress'>,
  ) {
    const { width: w, height: h, frameCount: n } = v.info;
    this.w = w;
    this.h = h;
    this.mode = a.mode === 'guided' && !detector ? 'robust' : a.mode;
    this.keys = keysOf(a, n);
    const lo = Math.max(0, Math.min(n, a.range?.[0] ?? 0));
    const hi = Math.max(lo, Math.min(n, a.range?.[1] ?? n));
    this.passes = planPasses(this.keys, lo, hi);
    this.total = this.passes.reduce((s, p) => s + Math.abs(p.to - this.keys[p.key].index), 0) + this.keys.length;
    this.dets = new Detections(detector, n, w, h);
    this.out = new TrackWriter(n, w, h, [lo, hi]);
    this.frames = new FrameSource(v);
    // Frames are copied as RGBA straight from the decoder where they can be (no canvas).
    this.copier = new FrameCopier(w, h);
  }

  async run(): Promise<void> {
    await this.prepareKeys();
    for (const p of this.passes) {
      this.dets.restart();
      if (p.dir === 1) await this.forward(p);
      else await this.backward(p);
    }
  }

  private tick(): void {
    this.done++;
    if (this.done % 4 === 0 || this.done === this.total) this.ctx.progress(this.done, this.total);
  }

  private async rgbaOf(sample: VideoSample, into?: Uint8Array): Promise<Uint8Array> {
    const buf = into ?? new Uint8Array(this.w * this.h * 4);
    await this.copier.copy(sample, () => buf);
    return buf;
  }

  private async decodeOne(i: number): Promise<Uint8Array> {
    const s = await this.frames.frame(i);
    if (!s) throw new Error(`the key frame ${i} could not be decoded`);
    try {
      return await this.rgbaOf(s);
    } finally {
      s.close();
    }
  }

  private tracker(key: number, rgba: Uint8Array): EngineTracker {
    const d = this.keyDetections[key];
    const guide =
      this.mode === 'guided'
        ? { reference: d?.points ?? new Float32Array(0), gain: this.a.guideGain, headReference: d?.rigid }
        : undefined;
    const t = createTracker(rgba, this.w, this.h, this.keys[key].points, this.mode, this.a.edge, guide);
    if (key === 0) this.out.headFollowed = t.headFollowed;
    return t;
  }

  /** Each key: its own points, its detection, and its head as the first key's tracker measures it. */
  private async prepareKeys(): Promise<void> {
    let probe: EngineTracker | null = null;
    try {
      for (const [j, k] of this.keys.entries()) {
        const rgba = await this.decodeOne(k.index);
        this.dets.restart();
        const d = keyReference(k, await this.dets.at(k.index, rgba, KEY_SETTLE));
        this.keyDetections.push(d);
        if (j === 0) {
          if (this.keys.length > 1) probe = this.tracker(0, rgba);
          this.heads.push(IDENTITY);
        } else {
          // From the detector's landmarks (or, in `stabilized`, NCC's head estimate).
          this.heads.push(probe ? (probe.track(rgba, d?.points, d?.rigid).head as Head) : IDENTITY);
        }
        this.out.key(k.index, k.points, this.heads[j], this.dets.detector ? this.dets.found(k.index) : null);
        this.tick();
      }
    } finally {
      probe?.free();
    }
  }

  /** Frame `i` of pass `p`: the detector, then the pass's tracker `t`. */
  private async step(p: Pass, t: EngineTracker, i: number, rgba: Uint8Array): Promise<void> {
    const { time, dets } = this;
    time.mark('decode');
    const d = await dets.at(i, rgba);
    time.mark('detect');
    const r = t.track(rgba, d?.points, d?.rigid) as Step;
    time.mark('track');
    time.frames++;
    const found = dets.detector ? dets.found(i) : null;
    const confidence = r.confidence ?? (found === false ? 0.5 : 1);
    const key = this.keys[p.key].index;
    const from = p.blend ? this.keys[p.key - 1].index : key;
    const weight = p.blend ? (i - from) / (key - from) : 1;
    this.out.put(i, r, compose(r.head, this.heads[p.key]), confidence, found, weight);
    this.tick();
  }

  private async forward(p: Pass): Promise<void> {
    const k = this.keys[p.key];
    let t: EngineTracker | null = null;
    let i = k.index;
    const buf = new Uint8Array(this.w * this.h * 4);
    try {
      for await (const { index, sample } of decodeAhead(this.frames.frames(k.index, p.to + 1), DECODE_AHEAD)) {
        let rgba: Uint8Array;
        try {
          rgba = await this.rgbaOf(sample, buf);
        } finally {
          sample.close();
        }
        i = index;
        if (t) await this.step(p, t, index, rgba);
        else t = this.tracker(p.key, rgba);
      }
    } finally {
      t?.free();
    }
    if (!t) throw new Error(`the key frame ${k.index} could not be decoded`);
    for (i++; i <= p.to; i++, this.tick()) this.out.repeat(i, i - 1); // listed but not decodable
  }

  private async backward(p: Pass): Promise<void> {
    const k = this.keys[p.key];
    const t = this.tracker(p.key, await this.decodeOne(k.index));
    try {
      for (let end = k.index; end > p.to;) {
        const start = Math.max(p.to, end - BLOCK);
        const block: Uint8Array[] = [];
        for await (const { index, sample } of this.frames.frames(start, end)) {
          try {
            block[index - start] = await this.rgbaOf(sample);
          } finally {
            sample.close();
          }
        }
        for (let i = end - 1; i >= start; i--) {
          const rgba = block[i - start];
          if (rgba) await this.step(p, t, i, rgba);
          else {
            this.out.repeat(i, i + 1);
            this.tick();
          }
        }
        end = start;
      }
    } finally {
      t.free();
    }
  }
}
