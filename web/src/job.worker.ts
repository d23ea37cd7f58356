/**
 * Job worker: tracking (thesis ch. 3) and WebM export (ch. 4 per frame, then
 * encoding). One worker per job; cancelling terminates it.
 */
import {
  AudioSampleSink, AudioSampleSource, BufferTarget, canEncodeAudio, canEncodeVideo, Output, VideoSample,
  VideoSampleSource, WebMOutputFormat,
} from 'mediabunny';
import { serve, transferring, type JobContext } from './bridge';
import { createCompositor, createTracker, fapu, loadEngine, type TrackMode } from './engine';
import { FrameReader, FrameSource, probeVideo } from './video-io';

export interface TrackArgs {
  file: Blob;
  refIndex: number;
  refPoints: Float32Array;
  mode: TrackMode;
  edge: number;
}

export interface TrackOutput {
  points: Float32Array; // frameCount × 52
  states: Uint8Array;
  closed: Uint8Array;
  changed: Uint8Array;
  mw0: Float32Array;
  mh0: Float32Array;
  /** Frames actually decoded (the others repeat their neighbour's points). */
  decoded: number;
}

const BLOCK = 24; // frames held at once while tracking backwards

async function track(a: TrackArgs, ctx: JobContext) {
  await loadEngine();
  const v = await probeVideo(a.file);
  try {
    const { width: w, height: h, timestamps: ts } = v.info;
    const n = ts.length;
    const ref = Math.max(0, Math.min(n - 1, a.refIndex | 0));
    const out: TrackOutput = {
      points: new Float32Array(n * 52), states: new Uint8Array(n), closed: new Uint8Array(n),
      changed: new Uint8Array(n), mw0: new Float32Array(n), mh0: new Float32Array(n), decoded: 0,
    };
    const put = (i: number, p: Float32Array, state: number, closed: number, changed: boolean, mw: number, mh: number) => {
      out.points.set(p, i * 52);
      out.states[i] = state;
      out.closed[i] = closed;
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
          tracker = createTracker(refRgba, w, h, a.refPoints, a.mode, a.edge);
          put(i, a.refPoints, 0, 0, false, fapu.mw0(a.refPoints), fapu.mh0(a.refPoints));
        } else if (tracker) {
          const r = tracker.track(rgba);
          put(i, r.points, r.state, r.closed, r.changed, r.mw0, r.mh0);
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
      out.states[i] = out.states[i - 1];
      out.mw0[i] = out.mw0[i - 1];
      out.mh0[i] = out.mh0[i - 1];
      tick();
    }

    // Backward: ref−1 … 0, decoded in blocks (decoding runs forward only).
    if (ref > 0) {
      const back = createTracker(refRgba, w, h, a.refPoints, a.mode, a.edge);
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
            const r = back.track(rgba);
            put(k, r.points, r.state, r.closed, r.changed, r.mw0, r.mh0);
            decoded++;
          } else {
            out.points.copyWithin(k * 52, (k + 1) * 52, (k + 2) * 52);
          }
          tick();
        }
        end = start;
      }
      back.free();
    }
    out.decoded = decoded;
    return transferring(out, [out.points.buffer, out.states.buffer, out.closed.buffer, out.changed.buffer, out.mw0.buffer, out.mh0.buffer]);
  } finally {
    v.input.dispose();
  }
}

export interface ExportArgs {
  file: Blob;
  photo: { rgba: Uint8Array; width: number; height: number };
  photoPoints: Float32Array;
  refPoints: Float32Array;
  tracks: Float32Array;
  edge: number;
  hEdge: number;
}

async function exportWebm(a: ExportArgs, ctx: JobContext) {
  await loadEngine();
  const v = await probeVideo(a.file);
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

  const compositor = createCompositor(a.photo.rgba, pw, ph, a.photoPoints, a.refPoints, a.edge, a.hEdge);
  const reader = new FrameReader(info.width, info.height);
  const outCanvas = new OffscreenCanvas(pw, ph);
  const outCtx = outCanvas.getContext('2d');
  if (!outCtx) throw new Error('no 2D canvas in this worker');

  const frames = new FrameSource(v);
  const target = new BufferTarget();
  const output = new Output({ format: new WebMOutputFormat(), target });
  const videoSource = new VideoSampleSource({
    codec: videoCodec, bitrate: videoBitrate(pw, ph, info.fps), sizeChangeBehavior: 'deny',
  });
  // Made-up timestamps sit on the frame grid; real ones are kept as they are (they may vary).
  output.addVideoTrack(videoSource, info.timestampsValid ? {} : { frameRate: info.fps });
  let audioSource: AudioSampleSource | null = null;
  if (keepAudio && v.audio) {
    audioSource = new AudioSampleSource({
      codec: 'opus', bitrate: 96_000,
      transform: { sampleRate: 48_000, numberOfChannels: Math.min(2, Math.max(1, v.audio.numberOfChannels)) },
    });
    output.addAudioTrack(audioSource);
  }
  await output.start();
  const ts = info.timestamps;
  // Video timestamps start at ≥ 0; audio before 0 (encoder priming) is cut, as players do.
  const shift = -Math.min(0, ts[0]);
  const t0 = performance.now();
  let i = 0;
  let composeMs = 0;

  const videoLoop = async () => {
    for await (const { index, sample } of frames.frames(0)) {
      try {
        const rgba = reader.rgba(sample);
        const pts = a.tracks.subarray(index * 52, index * 52 + 52);
        const c0 = performance.now();
        const px = compositor.compose(rgba, info.width, info.height, pts);
        // putImageData copies synchronously, so a view into engine memory is fine here.
        outCtx.putImageData(new ImageData(new Uint8ClampedArray(px.buffer as ArrayBuffer, px.byteOffset, px.byteLength), pw, ph), 0, 0);
        composeMs += performance.now() - c0;
      } finally {
        sample.close();
      }
      const out = new VideoSample(outCanvas, { timestamp: ts[index] + shift, duration: 1 / info.fps });
      try {
        await videoSource.add(out);
      } finally {
        out.close();
      }
      i++;
      if (i % 3 === 0 || i === n) ctx.progress(Math.min(i, n), n);
    }
    videoSource.close();
  };
  const audioLoop = async () => {
    if (!audioSource || !v.audio) return;
    const sink = new AudioSampleSink(v.audio);
    for await (const raw of sink.samples()) {
      let s = raw;
      try {
        const t = s.timestamp + shift;
        if (t + s.duration <= 0) continue;
        if (t < 0) s = s.trim(Math.round(-t * s.sampleRate));
        s.setTimestamp(Math.max(0, t));
        await audioSource.add(s);
      } finally {
        if (s !== raw) s.close();
        raw.close();
      }
    }
    audioSource.close();
  };
  await Promise.all([videoLoop(), audioLoop()]);
  await output.finalize();
  compositor.free();
  v.input.dispose();
  const buffer = target.buffer;
  if (!buffer) throw new Error('the encoder produced no file');
  const seconds = (performance.now() - t0) / 1000;
  return transferring({
    buffer, mime: 'video/webm', codec: videoCodec, audio: keepAudio, notes, frames: i, seconds,
    fps: i / seconds, composeMsPerFrame: composeMs / Math.max(1, i),
  }, [buffer]);
}

/**
 * Video bitrate: 0.2 bit per pixel per frame (about 4 Mb/s for 720×1280 at 30 fps), so the
 * photo's pixels come through the encoder close to unchanged (≥ 35 dB PSNR on the first frame).
 */
function videoBitrate(w: number, h: number, fps: number): number {
  return Math.round(Math.max(1_000_000, Math.min(25_000_000, w * h * Math.min(60, fps || 30) * 0.2)));
}

serve({ track, export: exportWebm });
