/**
 * The WebM export in the job worker, from source to sink: the video model read
 * sequentially (blob-source.ts, media/video-io.ts), each frame's tracks from the
 * page (track-feed.ts), the engine's composition (thesis ch. 4), VP9/VP8 and
 * Opus through mediabunny, and the file in OPFS (export-store.ts, with the
 * packets in pooled buffers, packet-pool.ts) or in memory.
 */
import {
  AudioSample,
  AudioSampleSink,
  AudioSampleSource,
  BufferTarget,
  canEncodeAudio,
  canEncodeVideo,
  Output,
  VideoSample,
  VideoSampleSource,
  WebMOutputFormat,
} from 'mediabunny';
import { createCompositor, loadEngine, type EngineCompositor } from '../workers/engine';
import { decodeAhead, FrameCopier, FrameSource, openSequential, probeVideo, reopenSequential } from '../media/video-io';
import { transferring, type JobContext } from '../workers/serve';
import type { ExportArgs, ExportOutput, ExportStages } from '../workers/job-protocol';
import { AUDIO_LEAD, AudioBatcher, VideoClock } from './audio-encode';
import { createExportFile, type ExportFile } from './export-file';
import { PacketPool } from './packet-pool';
import { TrackFeed } from './track-feed';

/**
 * Bytes of buffers the encoded packets may take at most (packet-pool.ts): the muxer holds about a
 * cluster (≈ 2 s) of them plus the audio's lead, ≈ 1.5 MB at 4 Mb/s; beyond, fresh arrays.
 */
const PACKET_POOL_BYTES = 16 << 20;

/** Encoded frames the export may have handed to the encoder and not yet seen accepted. */
const IN_FLIGHT = 2;
/** Decoded frames waiting for the compositor at most (see `decodeAhead`). */
const DECODE_AHEAD = 6;

/** The one call of the compositor per exported frame (its input is already in `inputView`). */
function composeFrame(
  c: EngineCompositor,
  fw: number,
  fh: number,
  framePoints: Float32Array,
  head: Float32Array | undefined,
): Uint8Array {
  return c.composeInput(fw, fh, framePoints, head);
}

export async function exportWebm(a: ExportArgs, ctx: Pick<JobContext, 'progress'>) {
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
    const videoCodec = (await canEncodeVideo('vp9', { width: pw, height: ph }))
      ? 'vp9'
      : (await canEncodeVideo('vp8', { width: pw, height: ph }))
        ? 'vp8'
        : null;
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
      codec: videoCodec,
      bitrate: videoBitrate(pw, ph, info.fps),
      sizeChangeBehavior: 'deny',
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
        codec: 'opus',
        bitrate: 96_000,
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
      // source) lives until a full GC, so one is made per frame no more.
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
        const px = composeFrame(comp, info.width, info.height, tracks.points(index), tracks.head(index));
        if (
          !outView ||
          outView.buffer !== px.buffer ||
          outView.byteOffset !== px.byteOffset ||
          outView.byteLength !== px.byteLength
        )
          outView = px;
        const c1 = performance.now();
        st.compose += c1 - c0;
        const t = ts[index] + shift;
        // The one copy out of engine memory: the VideoFrame constructor copies the pixels.
        const frame = new VideoFrame(outView as Uint8Array<ArrayBuffer>, {
          format: 'RGBX',
          codedWidth: pw,
          codedHeight: ph,
          timestamp: Math.round(t * 1e6),
          duration: frameUs,
        });
        out = new VideoSample(frame, { timestamp: t, duration: 1 / info.fps });
        const c2 = performance.now();
        st.copyOut += c2 - c1;
        const added = videoSource.add(out).finally(() => out.close());
        clock.advance(t);
        inFlight.push(
          added.catch((e) => {
            failed ??= e;
          }),
        );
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
      mime: 'video/webm',
      codec: videoCodec,
      audio: keepAudio,
      notes,
      frames: i,
      seconds,
      fps: i / seconds,
      composeMsPerFrame: st.compose / per,
      stages,
      copyFallback: copier.fallback,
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
