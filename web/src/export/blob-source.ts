/**
 * Reading a model's file for the export without a new buffer per packet.
 *
 * In Chromium an ArrayBuffer that the browser made (`Blob.stream()` chunks, `arrayBuffer()`:
 * what mediabunny's `BlobSource` reads into) or that was handed to a browser API is never freed
 * by a scavenge, only by a full GC, which in a worker comes after tens of MB of them. So the
 * export worker kept ≈ the whole file it had read, up to ≈ 40 MB for any export over ≈ 15 s
 * (docs/decisions/006-export-memory.md).
 *
 * Here the file is read through BYOB readers into a fixed ring of blocks, and mediabunny is given
 * the blocks themselves (a packet is a view into one). A block is reused once the ring's size
 * more has been read, far beyond mediabunny's read-ahead (≈ 1 s of media a track; the ring holds
 * `MIN_POOL_SECONDS` of media at least). A BYOB read moves the block's memory into the stream and
 * back, which detaches every old view of it: a view still used after its block was reused reads
 * as empty (mediabunny then fails loudly) rather than as wrong bytes.
 */
import { Source } from 'mediabunny';

/** Bytes of one block (filled completely before any view of it is handed out). */
const BLOCK = 256 << 10;
/** Ring size at least, and in seconds of the file's media at least (see `pooledBlobSource`). */
const MIN_POOL = 4 << 20;
const MIN_POOL_SECONDS = 8;
const MAX_POOL = 64 << 20;
/** Gap ahead of a reader that is read through rather than starting a new stream. */
const SKIP = 1 << 20;
/** Readers kept at once: the video's and the audio's packets are read at different places. */
const CURSORS = 3;

interface Block {
  buf: ArrayBuffer;
  /** Views of the filled part, made once per fill. */
  bytes: Uint8Array;
  view: DataView;
  start: number;
  end: number;
  owner: Cursor | null;
}

/** What mediabunny's reader takes from a source: bytes holding [offset, offset + length). */
interface ReadResult {
  bytes: Uint8Array;
  view: DataView;
  offset: number;
}

interface Cursor {
  reader: ReadableStreamBYOBReader;
  /** The cursor's blocks, in file order, and the position its next block starts at. */
  blocks: Block[];
  pos: number;
  eof: boolean;
  used: number;
}

/** A buffer for ranges that cross two blocks (see `BlobRing.joined`). */
interface Join {
  buf: ArrayBuffer;
  /** `BlobRing.filled` when it was last handed out. */
  at: number;
}

class BlobRing {
  private ring: Block[];
  private next = 0;
  /** Bytes read into the ring so far. */
  private filled = 0;
  private joins: Join[] = [];
  private cursors: Cursor[] = [];
  private tick = 0;
  /** Reads run one at a time (they share the ring). */
  private queue: Promise<unknown> = Promise.resolve();

  constructor(
    private blob: Blob,
    pool: number,
  ) {
    const n = Math.max(4, Math.ceil(pool / BLOCK));
    this.ring = Array.from({ length: n }, () => {
      const buf = new ArrayBuffer(BLOCK);
      return { buf, bytes: new Uint8Array(buf, 0, 0), view: new DataView(buf, 0, 0), start: 0, end: 0, owner: null };
    });
  }

  /** [start, end) of the file: at once when a block holds it, else once it has been read. */
  read(start: number, end: number): ReadResult | Promise<ReadResult> {
    // A range too long for the ring (a header box of a huge file): read on its own.
    if (end - start > (this.ring.length * BLOCK) / 4) {
      return this.blob
        .slice(start, end)
        .arrayBuffer()
        .then((b) => ({ bytes: new Uint8Array(b), view: new DataView(b), offset: start }));
    }
    const ready = this.held(start, end);
    if (ready) return ready;
    const r = this.queue.then(() => this.readNow(start, end));
    this.queue = r.catch(() => {});
    return r;
  }

  dispose(): void {
    for (const c of this.cursors.splice(0)) void c.reader.cancel().catch(() => {});
  }

  private async readNow(start: number, end: number): Promise<ReadResult> {
    const c = this.cursorFor(start);
    while (c.pos < end) {
      if (c.eof) throw new Error(`the file ended at ${c.pos} bytes, before ${end}`);
      await this.fill(c);
    }
    const r = this.held(start, end);
    if (!r) throw new Error(`could not read bytes ${start}–${end} of the file`);
    return r;
  }

  /** The bytes if a cursor's blocks hold them: its block itself (nearly always), or a copy across two. */
  private held(start: number, end: number): ReadResult | null {
    for (const c of this.cursors) {
      const i = c.blocks.findIndex((b) => start >= b.start && start < b.end);
      if (i < 0) continue;
      const first = c.blocks[i];
      if (end > c.pos) return null;
      c.used = this.tick++;
      if (end <= first.end) return { bytes: first.bytes, view: first.view, offset: first.start };
      const out = this.joined(end - start);
      for (let k = i; k < c.blocks.length && c.blocks[k].start < end; k++) {
        const b = c.blocks[k];
        const from = Math.max(start, b.start);
        const to = Math.min(end, b.end);
        out.set(b.bytes.subarray(from - b.start, to - b.start), from - start);
      }
      return { bytes: out, view: new DataView(out.buffer, 0, out.byteLength), offset: start };
    }
    return null;
  }

  /**
   * `n` bytes for a range that crosses two blocks (one packet in ≈ 16 of a 720p video). A fresh
   * array each time was garbage that the decoder's chunk keeps until a full GC, so the
   * buffers are reused: one is handed out again only once the ring's size more has been read
   * since, the life a block's packets get too. It is transferred first, which detaches every old
   * view of it: a view still used that late reads as empty (mediabunny fails loudly), not as
   * other bytes.
   */
  private joined(n: number): Uint8Array {
    const ringBytes = this.ring.length * BLOCK;
    let j = this.joins.find((x) => this.filled - x.at >= ringBytes && x.buf.byteLength >= n);
    if (j) {
      j.buf = moved(j.buf);
    } else {
      const old = this.joins.findIndex((x) => this.filled - x.at >= ringBytes);
      j = { buf: new ArrayBuffer(2 ** Math.ceil(Math.log2(Math.max(n, 1 << 12)))), at: 0 };
      if (old >= 0) this.joins[old] = j;
      else this.joins.push(j);
    }
    j.at = this.filled;
    return new Uint8Array(j.buf, 0, n);
  }

  /** A cursor holding `pos` or reaching it within `SKIP`, else a new stream starting at `pos`. */
  private cursorFor(pos: number): Cursor {
    const near = this.cursors.find((c) => c.blocks.length > 0 && pos >= c.blocks[0].start && pos <= c.pos + SKIP);
    if (near) return near;
    if (this.cursors.length >= CURSORS) {
      const old = this.cursors.reduce((a, b) => (a.used <= b.used ? a : b));
      this.drop(old);
    }
    const c: Cursor = {
      reader: this.blob.slice(pos).stream().getReader({ mode: 'byob' }),
      blocks: [],
      pos,
      eof: false,
      used: 0,
    };
    this.cursors.push(c);
    return c;
  }

  private drop(c: Cursor): void {
    this.cursors.splice(this.cursors.indexOf(c), 1);
    for (const b of c.blocks) b.owner = null;
    void c.reader.cancel().catch(() => {});
  }

  /** Reads the cursor's next block into the ring's oldest one. */
  private async fill(c: Cursor): Promise<void> {
    const b = this.ring[this.next];
    this.next = (this.next + 1) % this.ring.length;
    if (b.owner) {
      const o = b.owner;
      o.blocks.splice(o.blocks.indexOf(b), 1);
      if (o.blocks.length === 0 && o !== c) this.drop(o);
    }
    b.owner = c;
    b.start = b.end = c.pos;
    let buf = b.buf;
    let filled = 0;
    try {
      while (filled < BLOCK && !c.eof) {
        const { done, value } = await c.reader.read(new Uint8Array(buf, filled, BLOCK - filled));
        if (!value) throw new Error('the file could not be read (its reader was cancelled)');
        buf = value.buffer as ArrayBuffer;
        filled += value.byteLength;
        if (done) c.eof = true;
      }
    } finally {
      b.buf = buf.byteLength === BLOCK ? buf : new ArrayBuffer(BLOCK);
    }
    b.bytes = new Uint8Array(b.buf, 0, filled);
    b.view = new DataView(b.buf, 0, filled);
    b.end = c.pos + filled;
    c.pos += filled;
    this.filled += filled;
    c.blocks.push(b);
  }
}

/** The same memory in a new ArrayBuffer; `b` and its views are detached (length 0). */
function moved(b: ArrayBuffer): ArrayBuffer {
  const transfer = (b as { transfer?: () => ArrayBuffer }).transfer;
  return transfer ? transfer.call(b) : structuredClone(b, { transfer: [b] });
}

/** Can this browser read a Blob through a BYOB reader? */
function byobReadable(): boolean {
  try {
    const r = new Blob([new Uint8Array(1)]).stream().getReader({ mode: 'byob' });
    void r.cancel().catch(() => {});
    return true;
  } catch {
    return false;
  }
}

/**
 * The ring as a mediabunny source. mediabunny's public `CustomSource` copies every range that is
 * not one cache entry into a fresh array (≈ a third of the packets: its entries are 64 KiB) and
 * joins overlapping entries into fresh arrays: garbage again. So this implements `Source`'s three
 * internal members (`_read`, `_getFileSize`, `_dispose`, mediabunny 1.66; source.ts) and returns
 * the block itself: no copy at all unless a range crosses two blocks.
 */
class RingSource extends Source {
  constructor(
    private blob: Blob,
    private ring: BlobRing,
  ) {
    super();
  }

  _getFileSize(): number {
    return this.blob.size;
  }

  _read(start: number, end: number): ReadResult | Promise<ReadResult> | null {
    if (start < 0 || end > this.blob.size) return null;
    return this.ring.read(start, end);
  }

  _dispose(): void {
    this.ring.dispose();
  }
}

/**
 * A mediabunny source over `blob` for reading it once from start to end (the export), as above;
 * `seconds` is the media's length (sizes the ring). Null where blobs have no BYOB reader.
 */
export function pooledBlobSource(blob: Blob, seconds: number): Source | null {
  if (!byobReadable()) return null;
  const perSecond = seconds > 0 ? blob.size / seconds : 0;
  // Never more than the file itself (a short model's export keeps no more than before).
  const pool = Math.min(MAX_POOL, Math.max(MIN_POOL, MIN_POOL_SECONDS * perSecond), blob.size + BLOCK);
  return new RingSource(blob, new BlobRing(blob, pool));
}
