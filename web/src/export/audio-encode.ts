/**
 * The export's audio path: paced by the video (`VideoClock`), and batched into
 * one reused buffer on its way to the encoder (`AudioBatcher`).
 */
import { AudioSample } from 'mediabunny';

/**
 * Seconds the audio may run ahead of the video handed to the encoder. Unpaced, the audio loop
 * (decode, resample, Opus) finishes the whole track in the export's first seconds: the muxer then
 * queues every encoded audio packet until the video reaches it (O(length) memory), and the
 * resampler's buffers all become garbage at once (a 5-minute model's export peaked there).
 */
export const AUDIO_LEAD = 1;
/** Audio frames (per channel) handed to the encoder at once (`AudioBatcher`): ≈ 0.2 s at 48 kHz. */
const AUDIO_BATCH_FRAMES = 10 * 1024;

/** The timestamp of the last video frame handed to the encoder, for the audio loop to wait on. */
export class VideoClock {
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
 * freed only by a full GC. Here the AudioData is made from one buffer, with the
 * timestamp mediabunny derives from the sample's (`trunc(t · 10⁶)`), so that mediabunny hands it
 * to the encoder as it is. Batching makes the encoder's path (its mutex, promises, AudioData
 * clone: objects that outlive a scavenge) run once per batch rather than per decoded sample.
 */
export class AudioBatcher {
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
      format: 'f32-planar',
      sampleRate: this.rate,
      numberOfFrames: n,
      numberOfChannels: this.channels,
      timestamp: Math.trunc(this.t0 * 1e6),
      data,
    });
    const out = new AudioSample(audio);
    out.setTimestamp(this.t0);
    return out;
  }
}
