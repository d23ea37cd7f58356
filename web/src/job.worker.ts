/**
 * Job worker: tracking (thesis ch. 3) and WebM export (ch. 4 per frame, then
 * encoding). One worker per job; cancelling terminates it.
 */
import {
  BufferTarget, canEncodeAudio, canEncodeVideo, Conversion, Output, WebMOutputFormat,
  type VideoSample,
} from 'mediabunny';
import { serve, transferring, type JobContext } from './bridge';
import { createCompositor, createTracker, engineInfo, fapu, loadEngine, type TrackMode } from './engine';
import { FrameReader, openInput, probeVideo, VideoSampleSink } from './video-io';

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
  stub: boolean;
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
      changed: new Uint8Array(n), mw0: new Float32Array(n), mh0: new Float32Array(n), stub: !engineInfo().tracker,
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
    const sink = new VideoSampleSink(v.video);
    let done = 0;
    const tick = () => {
      done++;
      if (done % 4 === 0 || done === n) ctx.progress(done, n);
    };

    // Forward: reference frame, then ref+1 … n−1.
    let refRgba: Uint8Array | null = null;
    let tracker = null;
    let i = ref;
    for await (const sample of sink.samples(ts[ref])) {
      try {
        if (i >= n) break;
        const rgba = reader.rgba(sample);
        if (i === ref) {
          refRgba = rgba.slice();
          tracker = createTracker(refRgba, w, h, a.refPoints, a.mode, a.edge);
          put(i, a.refPoints, 0, 0, false, fapu.mw0(a.refPoints), fapu.mh0(a.refPoints));
        } else if (tracker) {
          const r = tracker.track(rgba);
          put(i, r.points, r.state, r.closed, r.changed, r.mw0, r.mh0);
        }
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
        for await (const sample of sink.samples(ts[start], ts[end])) {
          try {
            if (block.length >= end - start) break;
            block.push(reader.rgba(sample).slice());
          } finally {
            sample.close();
          }
        }
        for (let k = end - 1; k >= start; k--) {
          const rgba = block[k - start];
          if (rgba) {
            const r = back.track(rgba);
            put(k, r.points, r.state, r.closed, r.changed, r.mw0, r.mh0);
          } else {
            out.points.copyWithin(k * 52, (k + 1) * 52, (k + 2) * 52);
          }
          tick();
        }
        end = start;
      }
      back.free();
    }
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
  const probe = await probeVideo(a.file);
  const info = probe.info;
  probe.input.dispose();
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

  const input = openInput(a.file);
  const target = new BufferTarget();
  const output = new Output({ format: new WebMOutputFormat(), target });
  let i = 0;
  const conversion = await Conversion.init({
    input, output, tracks: 'primary',
    video: {
      codec: videoCodec, forceTranscode: true, bitrate: videoBitrate(pw, ph, info.fps), processedWidth: pw, processedHeight: ph,
      process: (sample: VideoSample) => {
        const k = Math.min(i, n - 1);
        const rgba = reader.rgba(sample);
        const pts = a.tracks.subarray(k * 52, k * 52 + 52);
        const px = compositor.compose(rgba, info.width, info.height, pts);
        outCtx.putImageData(new ImageData(new Uint8ClampedArray(px.buffer as ArrayBuffer, px.byteOffset, px.byteLength), pw, ph), 0, 0);
        i++;
        if (i % 3 === 0 || i === n) ctx.progress(Math.min(i, n), n);
        return outCanvas;
      },
    },
    audio: keepAudio ? { codec: 'opus', bitrate: 96_000 } : { discard: true },
  });
  if (!conversion.isValid) {
    const why = conversion.discardedTracks.map((d) => `${d.track.type}: ${d.reason}`).join(', ');
    throw new Error(`The export cannot be set up (${why}).`);
  }
  for (const d of conversion.discardedTracks) {
    if (d.track.type === 'audio' && keepAudio) notes.push(`The audio could not be kept (${d.reason}): the exported video is silent.`);
  }
  const t0 = performance.now();
  await conversion.execute();
  compositor.free();
  input.dispose();
  const buffer = target.buffer;
  if (!buffer) throw new Error('the encoder produced no file');
  const seconds = (performance.now() - t0) / 1000;
  return transferring({
    buffer, mime: 'video/webm', codec: videoCodec, audio: keepAudio, notes, frames: i, seconds,
    fps: i / seconds, stub: !engineInfo().compositor,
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
