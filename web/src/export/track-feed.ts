/**
 * The tracks, streamed from the page chunk by chunk to the export worker and to the media
 * worker (the preview), so that no worker holds a second copy of every frame's points
 * (memory must not grow with the model's length; 5 minutes of tracks are ≈ 2 MB).
 *
 * The page keeps its tracks and answers the worker over a MessagePort. The worker owns two
 * chunk buffers; each travels to the page and back transferred (not copied), so neither side
 * allocates a buffer per chunk. A chunk holds `frames × 52` points, then `frames × 4` head numbers.
 */

/** Frames a chunk holds (2 × 512 frames ≈ 230 KB in the worker). */
export const FEED_FRAMES = 512;
const POINTS = 52;
const HEAD = 4;

/** What a worker gets: the port to ask on, and what the page has. */
export interface TrackChannel {
  port: MessagePort;
  /** Frames the page has tracks for. */
  frames: number;
  /** Whether the page sends the head's similarity per frame (`TrackOutput.head`); else the head never moved. */
  withHead: boolean;
}

interface Request {
  start: number;
  buffer: ArrayBuffer;
}
interface Reply {
  start: number;
  frames: number;
  buffer: ArrayBuffer;
}

/**
 * Page side: a channel for one worker (its port goes to the worker, transferred) that answers
 * the worker's chunk requests from `points` (frameCount × 52) and `head` (frameCount × 4, or
 * absent), until `stop` closes it. The arrays must not change while it is open (the page
 * replaces its tracks, it never edits them).
 */
export function serveTracks(
  points: Float32Array,
  head: Float32Array | undefined,
): { tracks: TrackChannel; stop: () => void } {
  const total = Math.floor(points.length / POINTS);
  const { port1: port, port2 } = new MessageChannel();
  port.onmessage = (e: MessageEvent<Request>) => {
    const { start, buffer } = e.data;
    const cap = Math.floor(buffer.byteLength / 4 / (POINTS + HEAD));
    // The reply names the start asked for (the worker matches on it), even past the last frame.
    const first = Math.max(0, Math.trunc(start) || 0);
    const frames = Math.max(0, Math.min(cap, total - first));
    const p = new Float32Array(buffer, 0, cap * POINTS);
    const h = new Float32Array(buffer, cap * POINTS * 4, cap * HEAD);
    p.set(points.subarray(first * POINTS, (first + frames) * POINTS));
    if (head && head.length >= (first + frames) * HEAD) h.set(head.subarray(first * HEAD, (first + frames) * HEAD));
    else h.fill(0, 0, frames * HEAD);
    port.postMessage({ start: first, frames, buffer } satisfies Reply, [buffer]);
  };
  port.start();
  return {
    tracks: { port: port2, frames: total, withHead: head !== undefined },
    stop: () => {
      port.onmessage = null;
      port.close();
    },
  };
}

/** One of the worker's two chunks: at home (its views valid) or away at the page. */
interface Slot {
  start: number;
  frames: number;
  buffer: ArrayBuffer | null;
  points: Float32Array;
  head: Float32Array;
  /** While away: resolves when the chunk comes home. */
  arrived: Promise<void> | null;
  done: (() => void) | null;
}

/**
 * Worker side. Reads are meant to go in increasing frame order (other orders work, with a wait
 * at each jump): while the worker reads one chunk, the other one is being filled with the next.
 * `ready(index)` before `points(index)` and `head(index)`; it returns null when the frame is
 * already in hand (no promise per frame).
 */
export class TrackFeed {
  private readonly slots: [Slot, Slot];
  private readonly cap: number;
  private failure: Error | null = null;
  private closed = false;

  private readonly port: MessagePort;
  /** Frames the page has tracks for. */
  readonly frameCount: number;
  readonly withHead: boolean;

  constructor(channel: TrackChannel, chunkFrames = FEED_FRAMES) {
    const { port, frames: frameCount } = channel;
    this.port = port;
    this.frameCount = frameCount;
    this.withHead = channel.withHead;
    this.cap = Math.max(1, Math.min(chunkFrames, frameCount));
    const slot = (): Slot => ({
      start: -1,
      frames: 0,
      buffer: new ArrayBuffer(this.cap * (POINTS + HEAD) * 4),
      points: new Float32Array(0),
      head: new Float32Array(0),
      arrived: null,
      done: null,
    });
    this.slots = [slot(), slot()];
    port.onmessage = (e: MessageEvent<Reply>) => this.receive(e.data);
    port.onmessageerror = () => this.fail(new Error('the page could not send the tracks'));
    port.start();
    if (frameCount > 0) this.send(this.slots[0], 0);
    if (this.cap < frameCount) this.send(this.slots[1], this.cap);
  }

  private send(s: Slot, start: number): void {
    const buffer = s.buffer;
    if (!buffer) return;
    s.start = start;
    s.frames = 0;
    s.buffer = null;
    s.points = new Float32Array(0);
    s.head = new Float32Array(0);
    s.arrived = new Promise<void>((resolve) => {
      s.done = resolve;
    });
    this.port.postMessage({ start, buffer } satisfies Request, [buffer]);
  }

  private receive(r: Reply): void {
    const s = this.slots.find((x) => !x.buffer && x.start === r.start);
    if (!s || !(r.buffer instanceof ArrayBuffer)) return;
    const cap = Math.floor(r.buffer.byteLength / 4 / (POINTS + HEAD));
    s.buffer = r.buffer;
    s.frames = Math.max(0, Math.min(cap, r.frames));
    s.points = new Float32Array(r.buffer, 0, cap * POINTS);
    s.head = new Float32Array(r.buffer, cap * POINTS * 4, cap * HEAD);
    this.wake(s);
  }

  private wake(s: Slot): void {
    const done = s.done;
    s.done = null;
    s.arrived = null;
    done?.();
  }

  private fail(e: Error): void {
    this.failure ??= e;
    for (const s of this.slots) this.wake(s);
  }

  private holding(index: number): Slot | null {
    for (const s of this.slots) if (s.buffer && index >= s.start && index < s.start + s.frames) return s;
    return null;
  }

  /**
   * Null when frame `index` is in hand (or has no tracks), else a promise that resolves once it
   * is. Reading into a chunk sends the other one, if it holds earlier frames, for the next chunk.
   */
  ready(index: number): Promise<void> | null {
    return this.want(index, true);
  }

  /** `ready`; `retry`: after the wait, ask once more if the frame is still not in hand. */
  private want(index: number, retry: boolean): Promise<void> | null {
    if (this.closed) return null;
    if (this.failure) throw this.failure;
    if (!(index >= 0 && index < this.frameCount)) return null;
    const here = this.holding(index);
    if (here) {
      const other = this.slots[here === this.slots[0] ? 1 : 0];
      const next = here.start + here.frames;
      if (other.buffer && other.start < here.start && next < this.frameCount) this.send(other, next);
      return null;
    }
    const coming = this.slots.find((s) => !s.buffer && index >= s.start && index < s.start + this.cap);
    let wait: Promise<unknown>;
    if (coming?.arrived) wait = coming.arrived;
    else {
      // A jump: a chunk at home goes for it; with both away, wait for one and ask again.
      const home = this.slots.find((s) => s.buffer);
      if (home) {
        this.send(home, index);
        wait = home.arrived as Promise<void>;
      } else wait = Promise.race(this.slots.map((s) => s.arrived));
    }
    return wait.then(() => {
      if (this.failure) throw this.failure;
      // In hand: this call sends the other chunk on. Else (a race of jumps) ask once more; after
      // that the frame has no tracks on the page's side (`points` is then empty).
      if (this.holding(index) || retry) return this.want(index, false) ?? undefined;
      return undefined;
    });
  }

  /** Frame `index`'s 52 points (empty when the page has none); valid until the next `ready`. */
  points(index: number): Float32Array {
    const s = this.holding(index);
    if (!s) return new Float32Array(0);
    const i = index - s.start;
    return s.points.subarray(i * POINTS, i * POINTS + POINTS);
  }

  /** Frame `index`'s head similarity; undefined when the page sent none. */
  head(index: number): Float32Array | undefined {
    if (!this.withHead) return undefined;
    const s = this.holding(index);
    if (!s) return undefined;
    const i = index - s.start;
    return s.head.subarray(i * HEAD, i * HEAD + HEAD);
  }

  /**
   * Stops reading: a `ready` still waiting (its chunk away at the page) resolves, and from then
   * on every frame has no points (`points` is empty), as past the page's last frame.
   */
  close(): void {
    this.closed = true;
    this.port.onmessage = null;
    this.port.close();
    for (const s of this.slots) {
      s.buffer = null;
      s.frames = 0;
      this.wake(s);
    }
  }
}
