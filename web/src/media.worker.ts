/**
 * Media worker: owns the loaded video model, decodes single frames for the
 * editor and timeline, composes the talking photo for display, and streams
 * frames during playback. One per loaded video; the page replaces it when the
 * video changes.
 */
import { serve, transferring, type JobContext } from './bridge';
import { createCompositor, loadEngine, type EngineCompositor } from './engine';
import { AudioSampleSink } from 'mediabunny';
import { FrameReader, FrameSource, probeVideo, type OpenVideo } from './video-io';

let open: OpenVideo | null = null;
let sink: FrameSource | null = null;
let reader: FrameReader | null = null;
let stillReader: FrameReader | null = null;
let photo: { rgba: Uint8Array; width: number; height: number } | null = null;
let compositor: EngineCompositor | null = null;
let composerKey: { photoPoints: Float32Array; refPoints: Float32Array; edge: number; hEdge: number } | null = null;
let tracks: Float32Array | null = null; // frameCount × 52
let heads: Float32Array | null = null; // frameCount × 4, the head's similarity (or null: never moved)
let playGen = 0;
let clockIndex = 0;
let clockWaiter: (() => void) | null = null;

function framePoints(i: number): Float32Array | null {
  if (!tracks || !open) return null;
  if ((i + 1) * 52 > tracks.length) return null;
  return tracks.subarray(i * 52, (i + 1) * 52);
}

function headOf(i: number): Float32Array | undefined {
  if (!heads || !tracks || (i + 1) * 4 > heads.length) return undefined;
  return heads.subarray(i * 4, (i + 1) * 4);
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

/** The talking photo for frame i, or null (no points yet, or the engine refused: see composeError). */
async function composeBitmap(rgba: Uint8Array, i: number): Promise<ImageBitmap | null> {
  const pts = framePoints(i) ?? (composerKey && i === refIndex ? composerKey.refPoints : null);
  if (!pts || !reader || !photo) return null;
  let out: Uint8Array;
  try {
    const c = ensureCompositor();
    if (!c) return null;
    out = c.compose(rgba, reader.width, reader.height, pts, framePoints(i) ? headOf(i) : undefined);
    composeError = null;
  } catch (e) {
    composeError = e instanceof Error ? e.message : String(e);
    return null;
  }
  // Copy out of engine memory before anything else runs.
  const img = new ImageData(new Uint8ClampedArray(out), photo.width, photo.height);
  return createImageBitmap(img);
}

let refIndex = 0;

async function renderFrame(i: number): Promise<{ index: number; frame: ImageBitmap; result: ImageBitmap | null; composeError: string | null }> {
  if (!open || !sink || !reader) throw new Error('no video loaded');
  const ts = open.info.timestamps;
  const idx = Math.max(0, Math.min(ts.length - 1, i | 0));
  const sample = await sink.frame(idx);
  if (!sample) throw new Error(`frame ${idx + 1} could not be decoded`);
  try {
    const rgba = reader.rgba(sample);
    const result = await composeBitmap(rgba, idx);
    const frame = await createImageBitmap(reader.canvas);
    return { index: idx, frame, result, composeError };
  } finally {
    sample.close();
  }
}

serve({
  async open(args: { file: Blob }) {
    await loadEngine();
    open?.input.dispose();
    open = await probeVideo(args.file);
    sink = new FrameSource(open);
    reader = new FrameReader(open.info.width, open.info.height);
    tracks = null;
    heads = null;
    resetCompositor();
    return { info: open.info };
  },

  async frame(args: { index: number }) {
    const r = await renderFrame(args.index);
    return transferring(r, r.result ? [r.frame, r.result] : [r.frame]);
  },

  /**
   * One frame as an ImageBitmap of the video's size, drawn on a canvas of its
   * own (the display's canvas may be in use by a `frame` or `play` call): the
   * page's face detector runs on it.
   */
  async still(args: { index: number }) {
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
  async rgba(args: { index: number }) {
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

  /** The whole audio track as planar float channels, for playback in the page. */
  async audio() {
    if (!open?.audio || !open.info.audioDecodable) return null;
    const sink = new AudioSampleSink(open.audio);
    const parts: Float32Array[][] = [];
    let sampleRate = 0;
    let channels = 0;
    let start = Infinity;
    let total = 0;
    for await (const s of sink.samples()) {
      try {
        if (!sampleRate) {
          sampleRate = s.sampleRate;
          channels = Math.min(2, s.numberOfChannels);
        }
        if (s.sampleRate !== sampleRate) continue;
        start = Math.min(start, s.timestamp);
        const planes: Float32Array[] = [];
        for (let c = 0; c < channels; c++) {
          const buf = new Float32Array(s.numberOfFrames);
          s.copyTo(buf, { planeIndex: Math.min(c, s.numberOfChannels - 1), format: 'f32-planar' });
          planes.push(buf);
        }
        parts.push(planes);
        total += s.numberOfFrames;
      } finally {
        s.close();
      }
    }
    if (!total) return null;
    const out: Float32Array[] = [];
    for (let c = 0; c < channels; c++) {
      const ch = new Float32Array(total);
      let o = 0;
      for (const p of parts) {
        ch.set(p[c], o);
        o += p[c].length;
      }
      out.push(ch);
    }
    return transferring({ sampleRate, channels: out, start: Number.isFinite(start) ? start : 0 }, out.map((c) => c.buffer));
  },

  setPhoto(args: { rgba: Uint8Array; width: number; height: number } | null) {
    photo = args;
    resetCompositor();
  },

  setComposer(args: { photoPoints: Float32Array; refPoints: Float32Array; refIndex: number; edge: number; hEdge: number } | null) {
    composerKey = args;
    refIndex = args?.refIndex ?? 0;
    resetCompositor();
  },

  setTracks(args: { points: Float32Array | null; head?: Float32Array | null }) {
    tracks = args.points;
    heads = args.head ?? null;
  },

  clock(args: { index: number }) {
    clockIndex = args.index;
    clockWaiter?.();
  },

  stop() {
    playGen++;
    clockWaiter?.();
  },

  /** Streams frames from `from` on; drops frames the page's clock has passed; stays ≤ 3 frames ahead. */
  async play(args: { from: number; gen: number }, ctx: JobContext) {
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
        const rgba = reader.rgba(sample);
        const result = await composeBitmap(rgba, i);
        const frame = await createImageBitmap(reader.canvas);
        ctx.emit('frame', { index: i, frame, result, gen: args.gen }, result ? [frame, result] : [frame]);
      } finally {
        sample.close();
      }
    }
    ctx.emit('ended', { gen: args.gen });
    return null;
  },
});
