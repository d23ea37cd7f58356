/**
 * Tracking in the job worker (thesis ch. 3): the 26 points from the reference
 * frame forward to the end, then backward to frame 0 (decoded in blocks, since
 * decoding only runs forward). Only the points per frame are kept.
 */
import { createTracker, fapu, loadEngine, type GuideUse, type MouthState, type TrackerGuide } from '../workers/engine';
import { RIGID_NUMBERS } from '../detect/mapping';
import { FrameReader, FrameSource, probeVideo } from '../media/video-io';
import { transferring, type JobContext } from '../workers/serve';
import type { TrackArgs, TrackOutput } from '../workers/job-protocol';

/** The head's similarity of the reference frame itself. */
const IDENTITY_HEAD = [1, 0, 0, 0];

const BLOCK = 24; // frames held at once while tracking backwards

export async function trackVideo(a: TrackArgs, ctx: Pick<JobContext, 'progress'>) {
  await loadEngine();
  const v = await probeVideo(a.file);
  try {
    const { width: w, height: h, timestamps: ts } = v.info;
    const n = ts.length;
    const ref = Math.max(0, Math.min(n - 1, a.refIndex | 0));
    const out: TrackOutput = {
      points: new Float32Array(n * 52),
      head: new Float32Array(n * 4),
      states: new Uint8Array(n),
      closed: new Uint8Array(n),
      changed: new Uint8Array(n),
      mw0: new Float32Array(n),
      mh0: new Float32Array(n),
      decoded: 0,
      mode: a.mode,
      guidedFrames: 0,
      guideRejected: 0,
      headFollowed: false,
    };
    if (a.mode === 'guided' && !(a.guide && a.guide.length === n * 52)) {
      throw new Error(`guided tracking needs the detector's points for all ${n} frames`);
    }
    const detected = (i: number): Float32Array | undefined => a.guide?.subarray(i * 52, i * 52 + 52);
    const rigids = a.guideRigid?.length === n * RIGID_NUMBERS ? a.guideRigid : undefined;
    const rigid = (i: number): Float32Array | undefined => rigids?.subarray(i * RIGID_NUMBERS, (i + 1) * RIGID_NUMBERS);
    const guide: TrackerGuide | undefined =
      a.mode === 'guided'
        ? { reference: detected(ref) ?? new Float32Array(0), gain: a.guideGain, headReference: rigid(ref) }
        : undefined;
    const counted = (g: GuideUse) => {
      if (g === 'used') out.guidedFrames++;
      else if (g === 'rejected') out.guideRejected++;
    };
    const put = (
      i: number,
      p: Float32Array,
      head: ArrayLike<number>,
      state: MouthState,
      closed: readonly boolean[],
      changed: boolean,
      mw: number,
      mh: number,
    ) => {
      out.points.set(p, i * 52);
      out.head.set(head, i * 4);
      out.states[i] = state === 'closing' ? 1 : 0;
      out.closed[i] = closed.reduce((bits, c, k) => bits | (Number(c) << k), 0); // bit k: shape S(k+1)
      out.changed[i] = changed ? 1 : 0;
      out.mw0[i] = mw;
      out.mh0[i] = mh;
    };
    const reader = new FrameReader(w, h);
    const frames = new FrameSource(v);
    let done = 0;
    let decoded = 0;
    const tick = () => {
      done++;
      if (done % 4 === 0 || done === n) ctx.progress(done, n);
    };

    // Forward: reference frame, then ref+1 … n−1.
    let refRgba: Uint8Array | null = null;
    let tracker = null;
    let i = ref;
    for await (const { index, sample } of frames.frames(ref)) {
      try {
        i = index;
        const rgba = reader.rgba(sample);
        if (i === ref) {
          refRgba = rgba.slice();
          tracker = createTracker(refRgba, w, h, a.refPoints, a.mode, a.edge, guide);
          out.headFollowed = tracker.headFollowed;
          put(i, a.refPoints, IDENTITY_HEAD, 'opening', [], false, fapu.mw0(a.refPoints), fapu.mh0(a.refPoints));
        } else if (tracker) {
          const r = tracker.track(rgba, detected(i), rigid(i));
          counted(r.guide);
          put(i, r.points, r.head, r.state, r.closed, r.changed, r.mw0, r.mh0);
        }
        decoded++;
        i++;
        tick();
      } finally {
        sample.close();
      }
    }
    tracker?.free();
    if (!refRgba) throw new Error(`the reference frame ${ref} could not be decoded`);
    for (; i < n; i++) {
      // Frames listed but not decodable: keep the last points.
      out.points.copyWithin(i * 52, (i - 1) * 52, i * 52);
      out.head.copyWithin(i * 4, (i - 1) * 4, i * 4);
      out.states[i] = out.states[i - 1];
      out.mw0[i] = out.mw0[i - 1];
      out.mh0[i] = out.mh0[i - 1];
      tick();
    }

    // Backward: ref−1 … 0, decoded in blocks (decoding runs forward only).
    if (ref > 0) {
      const back = createTracker(refRgba, w, h, a.refPoints, a.mode, a.edge, guide);
      let end = ref; // exclusive
      while (end > 0) {
        const start = Math.max(0, end - BLOCK);
        const block: Uint8Array[] = [];
        for await (const { index, sample } of frames.frames(start, end)) {
          try {
            block[index - start] = reader.rgba(sample).slice();
          } finally {
            sample.close();
          }
        }
        for (let k = end - 1; k >= start; k--) {
          const rgba = block[k - start];
          if (rgba) {
            const r = back.track(rgba, detected(k), rigid(k));
            counted(r.guide);
            put(k, r.points, r.head, r.state, r.closed, r.changed, r.mw0, r.mh0);
            decoded++;
          } else {
            out.points.copyWithin(k * 52, (k + 1) * 52, (k + 2) * 52);
            out.head.copyWithin(k * 4, (k + 1) * 4, (k + 2) * 4);
          }
          tick();
        }
        end = start;
      }
      back.free();
    }
    out.decoded = decoded;
    return transferring(out, [
      out.points.buffer,
      out.head.buffer,
      out.states.buffer,
      out.closed.buffer,
      out.changed.buffer,
      out.mw0.buffer,
      out.mh0.buffer,
    ]);
  } finally {
    v.input.dispose();
  }
}
