/**
 * Job worker: tracking (thesis ch. 3) and WebM export (ch. 4 per frame, then
 * encoding). One worker per job; cancelling terminates it.
 */
import {
  AudioSample, AudioSampleSink, AudioSampleSource, BufferTarget, canEncodeAudio, canEncodeVideo, Output, VideoSample,
  VideoSampleSource, WebMOutputFormat,
} from 'mediabunny';
import { serve, transferring, type JobContext } from './bridge';
import {
  createCompositor, createTracker, fapu, loadEngine, type EngineCompositor, type GuideUse, type MouthState,
  type TrackerGuide, type TrackMode,
} from './engine';
import { createExportFile, type ExportFile } from './export-store';
import { PacketPool } from './packet-pool';
import { TrackFeed, type TrackChannel } from './track-feed';
import { RIGID_NUMBERS } from './detect/mapping';
import {
  decodeAhead, FrameCopier, FrameReader, FrameSource, openSequential, probeVideo, reopenSequential, type VideoInfo,
} from './video-io';

export interface TrackArgs {
  file: Blob;
  refIndex: number;
  refPoints: Float32Array;
  mode: TrackMode;
  edge: number;
  /** `guided` mode: the detector's points on every frame (frameCount × 52, NaN: no face; guide-pass.ts). */
  guide?: Float32Array;
  /** `guided` mode: the engine's gain (absent: the engine's default). */
  guideGain?: number;
  /** `guided` mode: the detector's rigid head landmarks on every frame (frameCount × `RIGID_NUMBERS`, NaN: no face). */
  guideRigid?: Float32Array;
}

export interface TrackOutput {
  points: Float32Array; // frameCount × 52
  /** The head's similarity per frame (frameCount × 4; see `TrackStep.head`): with it the
   * compositor undoes the head's motion, 16 bytes a frame instead of a second set of points. */
  head: Float32Array;
  states: Uint8Array;
  closed: Uint8Array;
  changed: Uint8Array;
  mw0: Float32Array;
  mh0: Float32Array;
  /** Frames actually decoded (the others repeat their neighbour's points). */
  decoded: number;
  /** The tracking mode that made these tracks. */
  mode: TrackMode;
  /** `guided` mode: frames whose detection pulled the points, and frames whose detection was ignored (too far off). */
  guidedFrames: number;
  guideRejected: number;
  /** `guided` mode: `head` follows the detector's rigid landmarks (the head's motion is compensated). */
  headFollowed: boolean;
}

/** The head's similarity of the reference frame itself. */
const IDENTITY_HEAD = [1, 0, 0, 0];

const BLOCK = 24; // frames held at once while tracking backwards

async function track(a: TrackArgs, ctx: JobContext) {
  await loadEngine();
  const v = await probeVideo(a.file);
  try {
    const { width: w, height: h, timestamps: ts } = v.info;
    const n = ts.length;
    const ref = Math.max(0, Math.min(n - 1, a.refIndex | 0));
    const out: TrackOutput = {
      points: new Float32Array(n * 52), head: new Float32Array(n * 4), states: new Uint8Array(n), closed: new Uint8Array(n),
      changed: new Uint8Array(n), mw0: new Float32Array(n), mh0: new Float32Array(n), decoded: 0, mode: a.mode,
      guidedFrames: 0, guideRejected: 0, headFollowed: false,
    };
    if (a.mode === 'guided' && !(a.guide && a.guide.length === n * 52)) {
      throw new Error(`guided tracking needs the detector's points for all ${n} frames`);
    }
    const detected = (i: number): Float32Array | undefined => a.guide?.subarray(i * 52, i * 52 + 52);
    const rigids = a.guideRigid?.length === n * RIGID_NUMBERS ? a.guideRigid : undefined;
    const rigid = (i: number): Float32Array | undefined => rigids?.subarray(i * RIGID_NUMBERS, (i + 1) * RIGID_NUMBERS);
    const guide: TrackerGuide | undefined = a.mode === 'guided'
      ? { reference: detected(ref) ?? new Float32Array(0), gain: a.guideGain, headReference: rigid(ref) }
      : undefined;
    const counted = (g: GuideUse) => {
      if (g === 'used') out.guidedFrames++;
      else if (g === 'rejected') out.guideRejected++;
    };
    const put = (
      i: number, p: Float32Array, head: ArrayLike<number>,
      state: MouthState, closed: readonly boolean[], changed: boolean, mw: number, mh: number,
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
    return transferring(out, [out.points.buffer, out.head.buffer, out.states.buffer, out.closed.buffer, out.changed.buffer, out.mw0.buffer, out.mh0.buffer]);
  } finally {
    v.input.dispose();
  }
}

export interface ExportArgs {
  file: Blob;
  photo: { rgba: Uint8Array; width: number; height: number };
  photoPoints: Float32Array;
  refPoints: Float32Array;
  /** The page's tracks (points and head per frame), streamed chunk by chunk (track-feed.ts). */
  tracks: TrackChannel;
  edge: number;
  hEdge: number;
  /** Name of the export file in OPFS (export-store.ts); the page deletes it on cancel. */
  outName?: string;
  /** The page's probe of `file` (its media worker's `probeVideo`); absent: the export probes it. */
  info?: VideoInfo;
}

/** Where a frame's time went in the export loop, ms a frame (the bench reports them). */
export interface ExportStages {
  /** Waiting for the decoder's next frame. */
  decode: number;
  /** Decoded frame → RGBA in the engine's input buffer. */
  copyIn: number;
  /** The engine's composition (`composeFrame`). */
  compose: number;
  /** Engine output → the VideoFrame handed to the encoder. */
  copyOut: number;
  /** Waiting on the encoder's (or the file's) backpressure. */
  encodeWait: number;
}

export interface ExportOutput {
  /** The WebM on disk (OPFS); absent when it was kept in memory (`buffer`). */
  file?: File;
  buffer?: ArrayBuffer;
  sink: 'opfs' | 'memory';
  bytes: number;
  mime: string;
  codec: string;
  audio: boolean;
  notes: string[];
  frames: number;
  seconds: number;
  fps: number;
  composeMsPerFrame: number;
  stages: ExportStages;
  /** Why decoded frames went through a canvas rather than `copyTo` (null when they did not). */
  copyFallback: string | null;
}

/**
 * Bytes of buffers the encoded packets may take at most (packet-pool.ts): the muxer holds about a
 * cluster (≈ 2 s) of them plus the audio's lead, ≈ 1.5 MB at 4 Mb/s; beyond, fresh arrays.
 */
const PACKET_POOL_BYTES = 16 << 20;

/** Encoded frames the export may have handed to the encoder and not yet seen accepted. */
const IN_FLIGHT = 2;
/** Decoded frames waiting for the compositor at most (see `decodeAhead`). */
const DECODE_AHEAD = 6;
/**
 * Seconds the audio may run ahead of the video handed to the encoder. Unpaced, the audio loop
 * (decode, resample, Opus) finishes the whole track in the export's first seconds: the muxer then
 * queues every encoded audio packet until the video reaches it (O(length) memory), and the
 * resampler's buffers all become garbage at once (a 5-minute model's export peaked there).
 */
const AUDIO_LEAD = 1;
/** Audio frames (per channel) handed to the encoder at once (`AudioBatcher`): ≈ 0.2 s at 48 kHz. */
const AUDIO_BATCH_FRAMES = 10 * 1024;

/** The timestamp of the last video frame handed to the encoder, for the audio loop to wait on. */
class VideoClock {
  private at = -Infinity;
  private done = false;
  private waiters: (() => void)[] = [];

  advance(t: number): void {
    this.at = t;
    this.wake();
  }

  /** No more video (finished or failed): nothing waits any longer. */
  finish(): void {
    this.done = true;
    this.wake();
  }

  /** Resolves once the video has reached `t` (or ended). */
  async reach(t: number): Promise<void> {
    while (!this.done && this.at < t) await new Promise<void>((r) => this.waiters.push(r));
  }

  private wake(): void {
    for (const w of this.waiters.splice(0)) w();
  }
}

/**
 * Decoded audio samples → the AudioData the encoder gets, through one reused buffer,
 * `AUDIO_BATCH_FRAMES` at a time (ten AAC samples of 1024 frames; contiguous ones only: a gap or a
 * change of channels or rate hands over what was gathered first). mediabunny re-times decoded samples (to the
 * sample grid), so their AudioData's timestamp no longer matches and its encoder copied every
 * sample into a fresh buffer for a new AudioData; a buffer handed to the browser that way is
 * freed only by a full GC (issue 5). Here the AudioData is made from one buffer, with the
 * timestamp mediabunny derives from the sample's (`trunc(t · 10⁶)`), so that mediabunny hands it
 * to the encoder as it is. Batching makes the encoder's path (its mutex, promises, AudioData
 * clone: objects that outlive a scavenge) run once per batch rather than per decoded sample.
 */
class AudioBatcher {
  /** Planar: channel c at [c · cap, c · cap + filled). */
  private buf = new Float32Array(0);
  private cap = 0;
  private channels = 0;
  private rate = 0;
  private filled = 0;
  private t0 = 0;
  /** One decoded sample's plane, and views made once (a view handed to the browser lives until a full GC too). */
  private scratch = new Float32Array(0);
  private scratchView: Float32Array<ArrayBuffer> = new Float32Array(0);
  private whole: Float32Array<ArrayBuffer> = new Float32Array(0);

  /** Adds a decoded sample at `t` s; a batch to encode when one is complete (close it), else null. */
  add(s: AudioSample, t: number): AudioSample | null {
    const frames = s.numberOfFrames;
    const channels = s.numberOfChannels;
    const shapeChanged = channels !== this.channels || s.sampleRate !== this.rate;
    const gap = Math.abs(t - (this.t0 + this.filled / (this.rate || 1))) * (this.rate || 1) >= 0.5;
    let out: AudioSample | null = null;
    if (this.filled > 0 && (shapeChanged || gap || this.filled + frames > this.cap)) out = this.flush();
    if (shapeChanged || frames > this.cap) {
      this.channels = channels;
      this.rate = s.sampleRate;
      this.cap = Math.max(frames, AUDIO_BATCH_FRAMES);
      this.buf = new Float32Array(this.cap * channels);
      this.whole = this.buf;
    }
    if (this.scratch.length < frames) this.scratch = new Float32Array(frames);
    if (this.scratchView.length !== frames) this.scratchView = this.scratch.subarray(0, frames);
    if (this.filled === 0) this.t0 = t;
    for (let c = 0; c < channels; c++) {
      s.copyTo(this.scratchView, { planeIndex: c, format: 'f32-planar' });
      this.buf.set(this.scratchView, c * this.cap + this.filled);
    }
    this.filled += frames;
    return out;
  }

  /** The samples gathered so far as one AudioSample (null when none); close it. */
  flush(): AudioSample | null {
    const n = this.filled;
    if (n === 0) return null;
    this.filled = 0;
    let data = this.whole;
    if (n !== this.cap) {
      // A short batch (a gap, the end): its planes moved together.
      for (let c = 1; c < this.channels; c++) this.buf.copyWithin(c * n, c * this.cap, c * this.cap + n);
      data = this.buf.subarray(0, n * this.channels);
    }
    // The AudioData copies the samples: the buffer is free again at once.
    const audio = new AudioData({
      format: 'f32-planar', sampleRate: this.rate, numberOfFrames: n, numberOfChannels: this.channels,
      timestamp: Math.trunc(this.t0 * 1e6), data,
    });
    const out = new AudioSample(audio);
    out.setTimestamp(this.t0);
    return out;
  }
}

/** The one call of the compositor per exported frame (its input is already in `inputView`). */
function composeFrame(
  c: EngineCompositor, fw: number, fh: number, framePoints: Float32Array, head: Float32Array | undefined,
): Uint8Array {
  return c.composeInput(fw, fh, framePoints, head);
}

async function exportWebm(a: ExportArgs, ctx: JobContext) {
  await loadEngine();
  const v = a.info ? await openSequential(a.file, a.info) : await reopenSequential(await probeVideo(a.file), a.file);
  const tracks = new TrackFeed(a.tracks);
  let compositor: EngineCompositor | null = null;
  let store: ExportFile | null = null;
  let uninstallPool: (() => void) | null = null;
  let ok = false;
  try {
    const info = v.info;
    const { width: pw, height: ph } = a.photo;
    const n = info.frameCount;
    const videoCodec = (await canEncodeVideo('vp9', { width: pw, height: ph })) ? 'vp9'
      : (await canEncodeVideo('vp8', { width: pw, height: ph })) ? 'vp8' : null;
    if (!videoCodec) throw new Error('This browser cannot encode VP9 or VP8 video at the photo size.');
    const opus = await canEncodeAudio('opus');
    const notes: string[] = [];
    let keepAudio = info.hasAudio;
    if (!info.hasAudio) notes.push('The video model has no audio: the exported video is silent.');
    else if (!info.audioDecodable) {
      keepAudio = false;
      notes.push(`The video model's audio (${info.audioCodec}) cannot be decoded here: the exported video is silent.`);
    } else if (!opus) {
      keepAudio = false;
      notes.push('This browser cannot encode Opus audio: the exported video is silent.');
    }

    compositor = createCompositor(a.photo.rgba, pw, ph, a.photoPoints, a.refPoints, a.edge, a.hEdge);
    const comp = compositor;
    const copier = new FrameCopier(info.width, info.height);
    const frames = new FrameSource(v);
    // The WebM streams into a file on disk; without OPFS it is kept in memory. On disk, the encoded
    // packets live in a pool whose buffers the file gives back as it writes them (packet-pool.ts).
    const pool = new PacketPool(PACKET_POOL_BYTES);
    store = a.outName ? await createExportFile(a.outName, (data) => pool.written(data)) : null;
    if (store) uninstallPool = pool.install();
    const memory = store ? null : new BufferTarget();
    const target = store ? store.target : (memory as BufferTarget);
    const output = new Output({ format: new WebMOutputFormat(), target });
    const videoSource = new VideoSampleSource({
      codec: videoCodec, bitrate: videoBitrate(pw, ph, info.fps), sizeChangeBehavior: 'deny',
    });
    // Made-up timestamps sit on the frame grid; real ones are kept as they are (they may vary).
    output.addVideoTrack(videoSource, info.timestampsValid ? {} : { frameRate: info.fps });
    let audioSource: AudioSampleSource | null = null;
    if (keepAudio && v.audio) {
      // Opus at 48 kHz, mono or stereo: resampled only when the model's audio is not that already
      // (mediabunny's resampler copies every sample through JS buffers).
      const channels = v.audio.numberOfChannels;
      const ready = v.audio.sampleRate === 48_000 && channels >= 1 && channels <= 2;
      audioSource = new AudioSampleSource({
        codec: 'opus', bitrate: 96_000,
        ...(ready ? {} : { transform: { sampleRate: 48_000, numberOfChannels: Math.min(2, Math.max(1, channels)) } }),
      });
      output.addAudioTrack(audioSource);
    }
    await output.start();
    const ts = info.timestamps;
    // Video timestamps start at ≥ 0; audio before 0 (encoder priming) is cut, as players do.
    const shift = -Math.min(0, ts[0]);
    const frameUs = Math.round(1e6 / info.fps);
    const t0 = performance.now();
    let i = 0;
    const st: ExportStages = { decode: 0, copyIn: 0, compose: 0, copyOut: 0, encodeWait: 0 };
    const clock = new VideoClock();

    const videoLoop = async () => {
      // Frames handed to the encoder whose `add` has not resolved yet (mediabunny's backpressure:
      // it resolves once the encoder queue has room). Up to IN_FLIGHT of them, so that the next
      // frame is composed while the encoder still has work queued.
      const inFlight: Promise<void>[] = [];
      let failed: unknown = null;
      // The engine's input and output views, kept while they stay valid (same buffer, not detached
      // by a memory growth): a view handed to the browser (the copy's destination, the VideoFrame's
      // source) lives until a full GC, so one is made per frame no more (issue 5).
      let inView: Uint8Array | null = null;
      let outView: Uint8Array | null = null;
      const input = (): Uint8Array => {
        if (!inView || inView.byteLength === 0) inView = comp.inputView(info.width, info.height);
        return inView;
      };
      let tq = performance.now();
      for await (const { index, sample } of decodeAhead(frames.frames(0), DECODE_AHEAD)) {
        try {
          const wait = tracks.ready(index);
          if (wait) await wait;
        } catch (e) {
          sample.close();
          throw e;
        }
        const q0 = performance.now();
        st.decode += q0 - tq;
        let out: VideoSample;
        try {
          await copier.copy(sample, input);
        } finally {
          sample.close();
        }
        const c0 = performance.now();
        st.copyIn += c0 - q0;
        const px = composeFrame(
          comp, info.width, info.height, tracks.points(index), tracks.head(index),
        );
        if (!outView || outView.buffer !== px.buffer || outView.byteOffset !== px.byteOffset || outView.byteLength !== px.byteLength) outView = px;
        const c1 = performance.now();
        st.compose += c1 - c0;
        const t = ts[index] + shift;
        // The one copy out of engine memory: the VideoFrame constructor copies the pixels.
        const frame = new VideoFrame(outView as Uint8Array<ArrayBuffer>, {
          format: 'RGBX', codedWidth: pw, codedHeight: ph, timestamp: Math.round(t * 1e6), duration: frameUs,
        });
        out = new VideoSample(frame, { timestamp: t, duration: 1 / info.fps });
        const c2 = performance.now();
        st.copyOut += c2 - c1;
        const added = videoSource.add(out).finally(() => out.close());
        clock.advance(t);
        inFlight.push(added.catch((e) => {
          failed ??= e;
        }));
        if (inFlight.length >= IN_FLIGHT) await inFlight.shift();
        if (failed) throw failed;
        tq = performance.now();
        st.encodeWait += tq - c2;
        i++;
        if (i % 3 === 0 || i === n) ctx.progress(Math.min(i, n), n);
      }
      await Promise.all(inFlight);
      if (failed) throw failed;
      videoSource.close();
    };
    const pacedVideoLoop = async () => {
      try {
        await videoLoop();
      } finally {
        clock.finish();
      }
    };
    const audioLoop = async () => {
      if (!audioSource || !v.audio) return;
      const sink = new AudioSampleSink(v.audio);
      const pcm = new AudioBatcher();
      const encode = async (batch: AudioSample | null) => {
        if (!batch || !audioSource) return;
        try {
          await audioSource.add(batch);
        } finally {
          batch.close();
        }
      };
      for await (const raw of sink.samples()) {
        let s = raw;
        try {
          const t = s.timestamp + shift;
          if (t + s.duration <= 0) continue;
          if (t < 0) s = s.trim(Math.round(-t * s.sampleRate));
          await clock.reach(t - AUDIO_LEAD);
          await encode(pcm.add(s, Math.max(0, t)));
        } finally {
          if (s !== raw) s.close();
          raw.close();
        }
      }
      await encode(pcm.flush());
      audioSource.close();
    };
    await Promise.all([pacedVideoLoop(), audioLoop()]);
    await output.finalize();
    const seconds = (performance.now() - t0) / 1000;
    const per = Math.max(1, i);
    const stages = Object.fromEntries(Object.entries(st).map(([k, x]) => [k, x / per])) as unknown as ExportStages;
    const common = {
      mime: 'video/webm', codec: videoCodec, audio: keepAudio, notes, frames: i, seconds,
      fps: i / seconds, composeMsPerFrame: st.compose / per, stages, copyFallback: copier.fallback,
    };
    let result: ExportOutput;
    if (store) {
      const file = await store.finish();
      result = { ...common, file, sink: 'opfs', bytes: file.size };
    } else {
      const buffer = memory?.buffer;
      if (!buffer) throw new Error('the encoder produced no file');
      result = { ...common, buffer, sink: 'memory', bytes: buffer.byteLength };
    }
    ok = true;
    return transferring(result, result.buffer ? [result.buffer] : []);
  } finally {
    uninstallPool?.();
    tracks.close();
    compositor?.free();
    v.input.dispose();
    if (!ok) await store?.discard();
  }
}

/**
 * Video bitrate: 0.2 bit per pixel per frame (about 4 Mb/s for 720×1280 at 30 fps), so the
 * photo's pixels come through the encoder close to unchanged (≥ 35 dB PSNR on the first frame).
 */
function videoBitrate(w: number, h: number, fps: number): number {
  return Math.round(Math.max(1_000_000, Math.min(25_000_000, w * h * Math.min(60, fps || 30) * 0.2)));
}

serve({ track, export: exportWebm });
