/**
 * Reading video models with mediabunny (MP4 and WebM only, to keep the bundle
 * small). Frames are decoded one at a time, never all at once.
 */
import {
  BlobSource,
  EncodedPacketSink,
  Input,
  MP4,
  VideoSampleSink,
  WEBM,
  type EncodedPacket,
  type InputAudioTrack,
  type InputVideoTrack,
  type VideoSample,
} from 'mediabunny';
import { pooledBlobSource } from '../export/blob-source';

export interface VideoInfo {
  width: number;
  height: number;
  frameCount: number;
  fps: number;
  duration: number;
  hasAudio: boolean;
  audioDecodable: boolean;
  codec: string;
  audioCodec: string | null;
  /** Duration the file's header announces when the readable frames cover clearly less (a truncated file). */
  truncatedFrom: number | null;
  /**
   * False when the file's frame timestamps do not increase (a broken mux, e.g. every frame at 0):
   * frames are then addressed by their order and `timestamps` are made up at `fps`.
   */
  timestampsValid: boolean;
  /** Presentation timestamps in seconds, one per frame, ascending. */
  timestamps: number[];
}

/**
 * Bytes of the file each open input keeps cached. Reads are sequential (frames in order, audio
 * beside them), so a small cache is enough; mediabunny's default (8 MiB) made every open input of
 * a long file hold 8 MiB, and a page has up to two open at once (media and job workers).
 */
const INPUT_CACHE_BYTES = 2 << 20;

export function openInput(blob: Blob): Input {
  return new Input({ formats: [MP4, WEBM], source: new BlobSource(blob, { maxCacheSize: INPUT_CACHE_BYTES }) });
}

export interface OpenVideo {
  input: Input;
  video: InputVideoTrack;
  audio: InputAudioTrack | null;
  info: VideoInfo;
}

/**
 * The audio track of `blob` opened for one pass from start to end (the preview's decode of the
 * whole track), read as `reopenSequential` reads; null where that source is not available. The
 * caller disposes `input`.
 */
export async function sequentialAudio(
  blob: Blob,
  seconds: number,
): Promise<{ input: Input; audio: InputAudioTrack | null } | null> {
  const source = pooledBlobSource(blob, seconds);
  if (!source) return null;
  const input = new Input({ formats: [MP4, WEBM], source });
  try {
    return { input, audio: await input.getPrimaryAudioTrack() };
  } catch (e) {
    input.dispose();
    throw e;
  }
}

/**
 * `blob` opened for one pass from start to end through `pooledBlobSource` (blob-source.ts), with
 * no new buffer per packet; null where that source is not available.
 */
async function openOnePass(blob: Blob, info: VideoInfo, withAudio: boolean): Promise<OpenVideo | null> {
  const source = pooledBlobSource(blob, info.duration);
  if (!source) return null;
  const input = new Input({ formats: [MP4, WEBM], source });
  try {
    const video = await input.getPrimaryVideoTrack();
    if (!video) throw new Error('This file has no video track.');
    const audio = withAudio ? await input.getPrimaryAudioTrack() : null;
    return { input, video, audio, info };
  } catch (e) {
    input.dispose();
    throw e;
  }
}

/**
 * The same video opened again for one pass from start to end (the export, see `openOnePass`).
 * `v` is disposed; where that source is not available, `v` itself is returned.
 */
export async function reopenSequential(v: OpenVideo, blob: Blob): Promise<OpenVideo> {
  const opened = await openOnePass(blob, v.info, !!v.audio);
  if (!opened) return v;
  v.input.dispose();
  return opened;
}

/**
 * The video model opened for one pass from start to end (the export) when the page has already
 * probed it (`info`, from `probeVideo` in the media worker): the file's index is not parsed and its
 * frame table not read a second time (on a 5-minute model the job worker's peak share fell from
 * 24.7 to 23.1–23.4 MB). Where the ring source is not available, the file is probed and
 * reopened as before.
 */
export async function openSequential(blob: Blob, info: VideoInfo): Promise<OpenVideo> {
  return (await openOnePass(blob, info, info.hasAudio)) ?? reopenSequential(await probeVideo(blob), blob);
}

/** Opens a video model and reads its frame table; throws a user-facing message when it cannot be used. */
export async function probeVideo(blob: Blob): Promise<OpenVideo> {
  const input = openInput(blob);
  let ok = false;
  try {
    let readable = false;
    try {
      readable = await input.canRead();
    } catch {
      readable = false;
    }
    if (!readable)
      throw new Error('This file is not a video talkface can read (use MP4 with H.264, or WebM with VP8/VP9).');
    const video = await input.getPrimaryVideoTrack();
    if (!video) throw new Error('This file has no video track.');
    const codec = (await video.getCodec()) ?? 'unknown';
    if (!(await video.canDecode())) {
      throw new Error(`This browser cannot decode the video's codec (${codec}); use H.264 MP4 or VP8/VP9 WebM.`);
    }
    const audio = await input.getPrimaryAudioTrack();
    const audioDecodable = audio ? await audio.canDecode().catch(() => false) : false;
    const { ts: rawTs, last } = await frameTimestamps(video);
    if (rawTs.length === 0) throw new Error('The video has no frames (the file may be truncated).');
    await checkComplete(video, last);
    const width = await video.getDisplayWidth();
    const height = await video.getDisplayHeight();
    const frameCount = rawTs.length;
    let timestampsValid = distinctShare(rawTs) > 0.9;
    let timestamps = rawTs;
    let fps: number;
    if (timestampsValid) {
      fps = frameRate(rawTs);
    } else {
      // Every frame at (nearly) one time: use the announced or the audio's duration to space them.
      let span = 0;
      try {
        span = (await input.getDurationFromMetadata()) ?? 0;
        if (audio) span = Math.max(span, await audio.computeDuration());
      } catch {
        span = 0;
      }
      fps = span > 0 ? snapRate(frameCount / span) : 30;
      timestamps = rawTs.map((_, i) => i / fps);
      timestampsValid = false;
    }
    const duration = timestamps[frameCount - 1] - timestamps[0] + 1 / fps;
    let truncatedFrom: number | null = null;
    try {
      const announced = await video.getDurationFromMetadata();
      if (timestampsValid && announced && announced - duration > Math.max(0.5, 0.05 * announced))
        truncatedFrom = announced;
    } catch {
      truncatedFrom = null;
    }
    ok = true;
    return {
      input,
      video,
      audio,
      info: {
        width,
        height,
        frameCount,
        fps,
        duration,
        hasAudio: !!audio,
        audioDecodable,
        truncatedFrom,
        codec,
        audioCodec: audio ? await audio.getCodec() : null,
        timestamps,
        timestampsValid,
      },
    };
  } catch (e) {
    if (e instanceof Error && /moov|incomplete|unexpected end|out of bounds/i.test(e.message))
      throw new Error(TRUNCATED);
    if (e instanceof Error && /truncat|no frames|cannot decode|not a video|no video/.test(e.message)) throw e;
    throw new Error(`Could not read this video: ${e instanceof Error ? e.message : String(e)}`);
  } finally {
    if (!ok) input.dispose();
  }
}

async function frameTimestamps(video: InputVideoTrack): Promise<{ ts: number[]; last: EncodedPacket | null }> {
  const sink = new EncodedPacketSink(video);
  const ts: number[] = [];
  let last: EncodedPacket | null = null;
  for await (const p of sink.packets(undefined, undefined, { metadataOnly: true })) {
    ts.push(p.timestamp);
    last = p;
  }
  ts.sort((a, b) => a - b);
  return { ts, last };
}

/**
 * A truncated file lists frames whose bytes are missing: read the last packet
 * (in file order) and compare its size with the one the index gives.
 */
async function checkComplete(video: InputVideoTrack, lastMeta: EncodedPacket | null): Promise<void> {
  if (!lastMeta) return;
  const sink = new EncodedPacketSink(video);
  let last: EncodedPacket | null = null;
  try {
    last = await sink.getPacket(lastMeta.timestamp);
  } catch {
    last = null;
  }
  if (!last || last.data.byteLength === 0 || (lastMeta.byteLength > 0 && last.data.byteLength < lastMeta.byteLength)) {
    throw new Error(TRUNCATED);
  }
}

const TRUNCATED = 'The video file is truncated or damaged: part of it is missing. Re-export or re-download it.';

/** Reads RGBA pixels of decoded samples through one reusable canvas. */
export class FrameReader {
  readonly canvas: OffscreenCanvas;
  private ctx: OffscreenCanvasRenderingContext2D;

  constructor(
    readonly width: number,
    readonly height: number,
  ) {
    this.canvas = new OffscreenCanvas(width, height);
    const ctx = this.canvas.getContext('2d', { willReadFrequently: true });
    if (!ctx) throw new Error('no 2D canvas in this worker');
    this.ctx = ctx;
  }

  draw(sample: VideoSample): void {
    sample.drawWithFit(this.ctx, { fit: 'fill' });
  }

  rgba(sample: VideoSample): Uint8Array {
    this.draw(sample);
    const d = this.ctx.getImageData(0, 0, this.width, this.height).data;
    return new Uint8Array(d.buffer, d.byteOffset, d.byteLength);
  }
}

/**
 * Copies decoded samples as RGBA straight into a buffer the caller names (the engine's input
 * view): `VideoFrame.copyTo` with `format: 'RGBA'` converts from the decoder's YUV in one pass,
 * with no canvas in between. Frames that need scaling, rotation or a flip, and browsers whose
 * `copyTo` cannot convert (it throws), go through a canvas (`FrameReader`) instead.
 */
export class FrameCopier {
  private reader: FrameReader | null = null;
  /** Why frames go through the canvas (null while `copyTo` is used). */
  fallback: string | null = null;

  constructor(
    readonly width: number,
    readonly height: number,
  ) {}

  /** `target` is asked for the destination only when the pixels are ready to be written. */
  async copy(sample: VideoSample, target: () => Uint8Array): Promise<void> {
    if (this.fallback === null && this.direct(sample)) {
      try {
        await sample.copyTo(target(), { format: 'RGBA', colorSpace: 'srgb' });
        return;
      } catch (e) {
        this.fallback = `copyTo: ${e instanceof Error ? e.message : String(e)}`;
      }
    }
    this.reader ??= new FrameReader(this.width, this.height);
    const px = this.reader.rgba(sample);
    target().set(px);
  }

  /** Can the sample's own pixels be used as they are (no scaling, rotation or flip)? */
  private direct(s: VideoSample): boolean {
    const r = s.visibleRect;
    return (
      s.rotation === 0 &&
      !s.flip &&
      r.width === this.width &&
      r.height === this.height &&
      s.squarePixelWidth === r.width &&
      s.squarePixelHeight === r.height
    );
  }
}

const COMMON_RATES = [23.976, 24, 25, 29.97, 30, 48, 50, 59.94, 60, 90, 120];

/**
 * Frame rate from the frame timestamps, snapped to a common rate when within 1 %.
 */
export function frameRate(ts: number[]): number {
  if (ts.length < 2) return 30;
  if (!(ts[ts.length - 1] > ts[0])) return 30;
  // The mean step over the whole clip: exact for constant rates even when the container rounds
  // timestamps (WebM: milliseconds), and the average for variable rates (webcam recordings).
  const fps = (ts.length - 1) / (ts[ts.length - 1] - ts[0]);
  return snapRate(fps);
}

/** The nearest common frame rate when within 1 %, else the rate itself. */
export function snapRate(fps: number): number {
  let best = fps;
  let bestErr = 0.01;
  for (const r of COMMON_RATES) {
    const err = Math.abs(fps - r) / r;
    if (err < bestErr) {
      best = r;
      bestErr = err;
    }
  }
  return best;
}

function distinctShare(ts: number[]): number {
  let distinct = 1;
  for (let i = 1; i < ts.length; i++) if (ts[i] - ts[i - 1] > 1e-6) distinct++;
  return distinct / ts.length;
}

/**
 * Decoded frames by index, in order. With valid timestamps it seeks; without
 * (see `VideoInfo.timestampsValid`) it decodes from the start and counts.
 */
export class FrameSource {
  private sink: VideoSampleSink;

  constructor(private v: OpenVideo) {
    this.sink = new VideoSampleSink(v.video);
  }

  /** Frames from..to−1 (to defaults to the end), in order, each with its index. Close every sample. */
  async *frames(from: number, to?: number): AsyncGenerator<{ index: number; sample: VideoSample }> {
    const { timestamps: ts, timestampsValid, frameCount } = this.v.info;
    const end = Math.min(frameCount, to ?? frameCount);
    if (from >= end) return;
    let i = timestampsValid ? from : 0;
    const it = timestampsValid
      ? this.sink.samples(ts[from], end < frameCount ? ts[end] : undefined)
      : this.sink.samples();
    try {
      for await (const sample of it) {
        if (i >= end) {
          sample.close();
          break;
        }
        if (i < from) {
          sample.close();
          i++;
          continue;
        }
        yield { index: i, sample };
        i++;
      }
    } finally {
      await it.return(undefined);
    }
  }

  /** One frame (null when it cannot be decoded). */
  async frame(i: number): Promise<VideoSample | null> {
    const { timestamps: ts, timestampsValid } = this.v.info;
    if (timestampsValid) return this.sink.getSample(ts[i]);
    for await (const f of this.frames(i, i + 1)) return f.sample;
    return null;
  }
}

/**
 * Decodes ahead: pulls frames from `source` into a buffer of up to `depth` while the consumer
 * works on earlier ones, so that the decoder is fed whenever the thread is free (mediabunny's own
 * queue holds 4 frames, decoder included). Frames left over when the consumer stops are closed.
 */
export async function* decodeAhead(
  source: AsyncGenerator<{ index: number; sample: VideoSample }>,
  depth: number,
): AsyncGenerator<{ index: number; sample: VideoSample }> {
  const buf: { index: number; sample: VideoSample }[] = [];
  let ended = false;
  let error: unknown = null;
  let stop = false;
  // Wakers of the consumer (a frame came) and of the producer (room in the buffer).
  const sig: { wake: (() => void) | null; room: (() => void) | null } = { wake: null, room: null };
  const producer = (async () => {
    try {
      for await (const f of source) {
        if (stop) {
          f.sample.close();
          break;
        }
        buf.push(f);
        sig.wake?.();
        while (buf.length >= depth && !stop) await new Promise<void>((r) => (sig.room = r));
      }
    } catch (e) {
      error = e;
    } finally {
      ended = true;
      sig.wake?.();
    }
  })();
  try {
    for (;;) {
      const f = buf.shift();
      if (f) {
        sig.room?.();
        sig.room = null;
        yield f;
        continue;
      }
      if (error) throw error;
      if (ended) return;
      await new Promise<void>((r) => (sig.wake = r));
      sig.wake = null;
    }
  } finally {
    stop = true;
    sig.room?.();
    await producer;
    for (const f of buf.splice(0)) f.sample.close();
  }
}

/** Index of the frame whose timestamp is nearest to t. */
export function nearestFrame(ts: number[], t: number): number {
  let lo = 0;
  let hi = ts.length - 1;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] < t) lo = mid + 1;
    else hi = mid;
  }
  if (lo > 0 && Math.abs(ts[lo - 1] - t) <= Math.abs(ts[lo] - t)) return lo - 1;
  return lo;
}

export { VideoSampleSink };
