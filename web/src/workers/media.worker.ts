/**
 * Media worker: owns the loaded video model, decodes single frames for the
 * editor and timeline, composes the talking photo for display, and streams
 * frames during playback. One per loaded video; the page replaces it when the
 * video changes.
 */
import { AudioSampleSink } from 'mediabunny';
import type { InputAudioTrack, VideoSample } from 'mediabunny';
import { createCompositor, loadEngine, type EngineCompositor } from './engine';
import { TrackFeed } from '../export/track-feed';
import { FrameCopier, FrameReader, FrameSource, probeVideo, sequentialAudio, type OpenVideo } from '../media/video-io';
import type { ComposerArgs, DecodedAudio, FrameReply, MediaApi, MediaEvents, PhotoPixels } from './media-protocol';
import { serve, transferring } from './serve';

let open: OpenVideo | null = null;
/** The file `open` was read from. */
let openFile: Blob | null = null;
let sink: FrameSource | null = null;
let reader: FrameReader | null = null;
let stillReader: FrameReader | null = null;
let photo: PhotoPixels | null = null;
let compositor: EngineCompositor | null = null;
let composerKey: ComposerArgs | null = null;
/**
 * The page's tracks, read chunk by chunk (track-feed.ts): the page keeps the only copy, so this
 * worker's memory does not grow with the model's length.
 */
let feed: TrackFeed | null = null;
let playGen = 0;
let clockIndex = 0;
let clockWaiter: (() => void) | null = null;

/**
 * Frame i's tracked points and head, or null (not tracked, or the tracks were replaced while
 * they were on their way). Valid until the next call: only `composeNow` calls it, one at a time.
 */
async function trackedPoints(i: number): Promise<{ points: Float32Array; head: Float32Array | undefined } | null> {
  const f = feed;
  if (!f || !open) return null;
  try {
    const wait = f.ready(i);
    if (wait) await wait;
  } catch {
    return null; // the page could not send them: shown untracked rather than failing the frame
  }
  if (f !== feed) return null;
  const points = f.points(i);
  return points.length === 52 ? { points, head: f.head(i) } : null;
}

function ensureCompositor(): EngineCompositor | null {
  if (compositor) return compositor;
  if (!photo || !composerKey) return null;
  const k = composerKey;
  compositor = createCompositor(photo.rgba, photo.width, photo.height, k.photoPoints, k.refPoints, k.edge, k.hEdge);
  return compositor;
}

function resetCompositor(): void {
  compositor?.free();
  compositor = null;
}

let composeError: string | null = null;

/**
 * Buffers reused for every frame shown, so that scrubbing and playback make no per-frame garbage
 * (a 720p frame read with `getImageData` is a fresh 3.7 MB buffer each time, and a worker that
 * goes idle keeps such garbage until something else makes it collect): the decoded frame's RGBA
 * (`VideoFrame.copyTo`, see `FrameCopier`) and the composed photo copied out of engine memory.
 */
let frameRgba: Uint8Array | null = null;
let copier: FrameCopier | null = null;
let outImage: ImageData | null = null;

/** The decoded sample's RGBA in `frameRgba` (reused). */
async function sampleRgba(sample: VideoSample): Promise<Uint8Array> {
  if (!reader) throw new Error('no video loaded');
  const { width: w, height: h } = reader;
  if (!frameRgba || frameRgba.length !== w * h * 4) frameRgba = new Uint8Array(w * h * 4);
  if (!copier || copier.width !== w || copier.height !== h) copier = new FrameCopier(w, h);
  const buf = frameRgba;
  await copier.copy(sample, () => buf);
  return buf;
}

/** One composition at a time: they share `frameRgba` and `outImage` (a seek may come during playback). */
let composing: Promise<unknown> = Promise.resolve();

/** The talking photo for frame i, or null (no points yet, or the engine refused: see composeError). */
function composeBitmap(sample: VideoSample, i: number): Promise<ImageBitmap | null> {
  const run = composing.then(() => composeNow(sample, i));
  composing = run.catch(() => undefined);
  return run;
}

async function composeNow(sample: VideoSample, i: number): Promise<ImageBitmap | null> {
  const refOnly = () => (composerKey && i === refIndex ? composerKey.refPoints : null);
  // Untracked and not the reference frame: nothing to compose, so the frame is not even copied.
  if ((!feed && !refOnly()) || !reader || !photo || !ensureCompositor()) return null;
  const rgba = await sampleRgba(sample);
  // Looked up after the copy: a message handled meanwhile may have replaced the tracks.
  const tracked = await trackedPoints(i);
  const pts = tracked?.points ?? refOnly();
  let out: Uint8Array;
  try {
    const c = ensureCompositor();
    if (!c || !pts || !reader) return null;
    out = c.compose(rgba, reader.width, reader.height, pts, tracked?.head);
    composeError = null;
  } catch (e) {
    composeError = e instanceof Error ? e.message : String(e);
    return null;
  }
  // Copied out of engine memory before anything else runs (createImageBitmap copies it again).
  const p = photo;
  if (!p) return null;
  if (!outImage || outImage.width !== p.width || outImage.height !== p.height)
    outImage = new ImageData(p.width, p.height);
  outImage.data.set(out);
  return createImageBitmap(outImage);
}

let refIndex = 0;

async function renderFrame(i: number): Promise<FrameReply> {
  if (!open || !sink || !reader) throw new Error('no video loaded');
  const ts = open.info.timestamps;
  const idx = Math.max(0, Math.min(ts.length - 1, i | 0));
  const sample = await sink.frame(idx);
  if (!sample) throw new Error(`frame ${idx + 1} could not be decoded`);
  try {
    reader.draw(sample);
    const frame = await createImageBitmap(reader.canvas);
    try {
      const result = await composeBitmap(sample, idx);
      return { index: idx, frame, result, composeError };
    } catch (e) {
      frame.close();
      throw e;
    }
  } finally {
    sample.close();
  }
}

/** The whole audio track decoded into one buffer per channel (see the `audio` command). */
async function decodeAudio(track: InputAudioTrack, duration: number) {
  const sink = new AudioSampleSink(track);
  let out: Float32Array[] = [];
  let sampleRate = 0;
  let channels = 0;
  let start = Infinity;
  let total = 0;
  for await (const s of sink.samples()) {
    try {
      if (!sampleRate) {
        sampleRate = s.sampleRate;
        channels = Math.min(2, s.numberOfChannels);
        const length = Math.ceil((duration + 1) * sampleRate);
        out = Array.from({ length: channels }, () => new Float32Array(length));
      }
      if (s.sampleRate !== sampleRate) continue;
      start = Math.min(start, s.timestamp);
      const n = s.numberOfFrames;
      if (total + n > out[0].length) {
        const length = Math.max(total + n, Math.ceil(out[0].length * 1.5));
        out = out.map((ch) => {
          const grown = new Float32Array(length);
          grown.set(ch.subarray(0, total));
          return grown;
        });
      }
      for (let c = 0; c < channels; c++) {
        s.copyTo(out[c].subarray(total, total + n), {
          planeIndex: Math.min(c, s.numberOfChannels - 1),
          format: 'f32-planar',
        });
      }
      total += n;
    } finally {
      s.close();
    }
  }
  if (!total) return null;
  const used = out.map((ch) => ch.subarray(0, total));
  const audio: DecodedAudio = { sampleRate, channels: used, start: Number.isFinite(start) ? start : 0 };
  return transferring(
    audio,
    out.map((c) => c.buffer),
  );
}

serve<MediaApi, MediaEvents>({
  async open(args) {
    await loadEngine();
    open?.input.dispose();
    open = null;
    openFile = null;
    open = await probeVideo(args.file);
    openFile = args.file;
    sink = new FrameSource(open);
    reader = new FrameReader(open.info.width, open.info.height);
    feed?.close();
    feed = null;
    resetCompositor();
    return { info: open.info };
  },

  async frame(args) {
    const r = await renderFrame(args.index);
    return transferring(r, r.result ? [r.frame, r.result] : [r.frame]);
  },

  /**
   * One frame as an ImageBitmap of the video's size, drawn on a canvas of its
   * own (the display's canvas may be in use by a `frame` or `play` call): the
   * page's face detector runs on it.
   */
  async still(args) {
    if (!open || !sink) throw new Error('no video loaded');
    const idx = Math.max(0, Math.min(open.info.frameCount - 1, args.index | 0));
    const sample = await sink.frame(idx);
    if (!sample) throw new Error(`frame ${idx + 1} could not be decoded`);
    try {
      if (!stillReader || stillReader.width !== open.info.width || stillReader.height !== open.info.height) {
        stillReader = new FrameReader(open.info.width, open.info.height);
      }
      stillReader.draw(sample);
      const bitmap = await createImageBitmap(stillReader.canvas);
      return transferring({ index: idx, bitmap }, [bitmap]);
    } finally {
      sample.close();
    }
  },

  /** Raw RGBA of one frame (for the reference frame handed to jobs). */
  async rgba(args) {
    if (!open || !sink || !reader) throw new Error('no video loaded');
    const sample = await sink.frame(args.index);
    if (!sample) throw new Error(`frame ${args.index + 1} could not be decoded`);
    try {
      const px = reader.rgba(sample).slice();
      return transferring({ rgba: px, width: reader.width, height: reader.height }, [px.buffer]);
    } finally {
      sample.close();
    }
  },

  /**
   * The whole audio track as planar float channels, for playback in the page. Decoded straight
   * into one buffer per channel (sized from the video's duration, grown if the audio is longer),
   * so that no second copy of the track is made here. The file is read for it in one pass
   * through a fixed ring of buffers (blob-source.ts): read through the preview's own input, every
   * chunk of the file would stay in this worker's memory until a full GC.
   */
  async audio() {
    if (!open?.audio || !open.info.audioDecodable) return null;
    const pass = openFile ? await sequentialAudio(openFile, open.info.duration) : null;
    try {
      return await decodeAudio(pass?.audio ?? open.audio, open.info.duration);
    } finally {
      pass?.input.dispose();
    }
  },

  setPhoto(args) {
    photo = args;
    resetCompositor();
  },

  setComposer(args) {
    composerKey = args;
    refIndex = args?.refIndex ?? 0;
    resetCompositor();
  },

  /** The page's tracks as a channel to read them from (track-feed.ts), or null: none. */
  setTracks(args) {
    feed?.close();
    feed = args ? new TrackFeed(args.tracks) : null;
  },

  clock(args) {
    clockIndex = args.index;
    clockWaiter?.();
  },

  stop() {
    playGen++;
    clockWaiter?.();
  },

  /** Streams frames from `from` on; drops frames the page's clock has passed; stays ≤ 3 frames ahead. */
  async play(args, ctx) {
    if (!open || !sink || !reader) throw new Error('no video loaded');
    const gen = ++playGen;
    clockIndex = args.from;
    const n = open.info.frameCount;
    for await (const { index: i, sample } of sink.frames(args.from)) {
      try {
        if (gen !== playGen) break;
        while (i > clockIndex + 3 && gen === playGen) {
          await new Promise<void>((res) => {
            clockWaiter = res;
          });
          clockWaiter = null;
        }
        if (gen !== playGen) break;
        if (i < clockIndex - 1 && i < n - 1) continue; // late: skip composing this one
        reader.draw(sample);
        const frame = await createImageBitmap(reader.canvas);
        const result = await composeBitmap(sample, i);
        ctx.emit('frame', { index: i, frame, result, gen: args.gen }, result ? [frame, result] : [frame]);
      } finally {
        sample.close();
      }
    }
    ctx.emit('ended', { gen: args.gen });
    return null;
  },
});
