/**
 * Playback: the media worker streams composed frames ahead of a clock (the
 * audio's, when there is audio), and the player shows each when it is due,
 * dropping late ones. What it plays and where it shows come from its host.
 */
import type { WorkerBridge } from '../workers/bridge';
import type { MediaApi, MediaEvents, PlayFrame } from '../workers/media-protocol';

/** What the player needs from the page. */
export interface PlayerHost {
  /** The loaded video model's frame times (ascending seconds) and rate, or null. */
  video(): { timestamps: number[]; fps: number; frameCount: number } | null;
  media(): WorkerBridge<MediaApi, MediaEvents> | null;
  /** The decoded audio and the time of its first sample, or null (silent playback). */
  audio(): { buffer: AudioBuffer; start: number } | null;
  /** The frame shown (playback starts there). */
  current(): number;
  /** Shows a streamed frame (it becomes the current frame). */
  show(f: PlayFrame): void;
  /** Whether playback starts over at the end. */
  loop(): boolean;
  /** Playback stopped (the current frame is shown again, composed at rest). */
  paused(): void;
  /** Play / pause on the button. */
  label(playing: boolean): void;
}

export class Player {
  constructor(private readonly host: PlayerHost) {}

  playing = false;
  private gen = 0;
  private from = 0;
  private t0 = 0; // clock time at which frame `from` is due
  private ctx: AudioContext | null = null;
  private src: AudioBufferSourceNode | null = null;
  private queue: PlayFrame[] = [];
  private raf = 0;
  private lastShown = -1;

  private now(): number {
    return this.ctx && this.src ? this.ctx.currentTime : performance.now() / 1000;
  }

  toggle(): void {
    if (this.playing) this.pause();
    else this.play();
  }

  play(): void {
    const video = this.host.video();
    if (!video || !this.host.media() || this.playing) return;
    const n = video.frameCount;
    let from = this.host.current();
    if (from >= n - 1) from = 0;
    this.start(from);
  }

  private start(from: number): void {
    const video = this.host.video();
    const media = this.host.media();
    if (!video || !media) return;
    this.stopAudio();
    this.playing = true;
    this.from = from;
    this.queue = [];
    this.lastShown = -1;
    this.gen++;
    const gen = this.gen;
    const ts = video.timestamps;
    media.call('play', { from, gen }).catch(() => undefined);
    const audio = this.host.audio();
    if (audio) {
      this.ctx ??= new AudioContext();
      void this.ctx.resume();
      const src = this.ctx.createBufferSource();
      src.buffer = audio.buffer;
      src.connect(this.ctx.destination);
      const at = this.ctx.currentTime + 0.08;
      const offset = ts[from] - audio.start;
      if (offset >= 0) src.start(at, offset);
      else src.start(at - offset);
      this.src = src;
      this.t0 = at;
    } else {
      this.t0 = performance.now() / 1000 + 0.08;
    }
    this.host.label(true);
    const tick = () => {
      if (!this.playing || gen !== this.gen || this.host.video() !== video) return;
      const elapsed = this.now() - this.t0;
      const due = frameAt(ts, ts[this.from] + Math.max(0, elapsed));
      media.send('clock', { index: due });
      while (this.queue.length > 1 && this.queue[1].index <= due) {
        const old = this.queue.shift()!;
        old.frame.close();
        old.result?.close();
      }
      const f = this.queue[0];
      if (f && f.index <= due && f.index !== this.lastShown) {
        this.queue.shift();
        this.lastShown = f.index;
        this.host.show(f);
      }
      const endT = ts[ts.length - 1] + 1 / video.fps;
      if (ts[this.from] + elapsed >= endT) {
        if (this.host.loop()) {
          this.start(0);
          return;
        }
        this.pause();
        return;
      }
      this.raf = requestAnimationFrame(tick);
    };
    this.raf = requestAnimationFrame(tick);
  }

  onFrame(f: PlayFrame): void {
    if (!this.playing || f.gen !== this.gen) {
      f.frame.close();
      f.result?.close();
      return;
    }
    this.queue.push(f);
  }

  private stopAudio(): void {
    try {
      this.src?.stop();
    } catch {
      /* not started */
    }
    this.src?.disconnect();
    this.src = null;
  }

  pause(): void {
    if (!this.playing) return;
    this.playing = false;
    this.gen++;
    cancelAnimationFrame(this.raf);
    this.host.media()?.send('stop');
    this.stopAudio();
    for (const f of this.queue) {
      f.frame.close();
      f.result?.close();
    }
    this.queue = [];
    this.host.label(false);
    this.host.paused();
  }
}

export function frameAt(ts: number[], t: number): number {
  let lo = 0;
  let hi = ts.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (ts[mid] <= t + 1e-6) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}
