/**
 * The export's encoded packets in reused buffers.
 *
 * mediabunny copies every chunk its WebCodecs encoders output into a fresh array
 * (`EncodedPacket.fromEncodedChunk`: `chunk.copyTo(new Uint8Array(n))`), and the muxer holds the
 * packets until it writes their cluster (≈ 2 s of media). A buffer handed to the browser that way
 * is freed only by a full GC, which in the export worker comes ≈ 10 s into an export: every
 * packet until then was in the worker's peak (≈ 3 KB a frame; docs/decisions/006-export-memory.md).
 *
 * Here, while a pool is installed, those copies go into buffers of the pool instead, and a buffer
 * goes back to the pool once the export's target (export-store.ts) has written the packet's own
 * bytes to the file: that write is the muxer's last use of them. A packet that is never written
 * that way keeps its buffer (it is not reused, so it can never be overwritten while in use).
 */
import { EncodedPacket, type EncodedPacketSideData } from 'mediabunny';

/** Smallest buffer of the pool (2^MIN_CLASS bytes): audio packets are ≈ 400 bytes. */
const MIN_CLASS = 10;

export class PacketPool {
  /** Free buffers by size class k (2^k bytes). */
  private free: ArrayBuffer[][] = [];
  /** Every buffer of the pool, with the length of the packet it holds while lent out (0: free).
   * Entries are only ever added (a map whose entries come and go reallocates its table). */
  private slots = new Map<ArrayBuffer, { n: number }>();
  private bytes = 0;
  /** Packets copied into the pool, and packets that got a fresh array (pool full or too large). */
  pooled = 0;
  fresh = 0;

  /** `maxBytes`: the pool's buffers at most; packets beyond it get fresh arrays. */
  constructor(private readonly maxBytes: number) {}

  /** A view of `n` bytes for a packet, at the start of a buffer of the pool. */
  take(n: number): Uint8Array {
    let k = MIN_CLASS;
    while (2 ** k < n) k++;
    let buf = this.free[k]?.pop();
    if (!buf) {
      if (this.bytes + 2 ** k > this.maxBytes || n === 0) {
        this.fresh++;
        return new Uint8Array(n);
      }
      buf = new ArrayBuffer(2 ** k);
      this.bytes += 2 ** k;
      this.slots.set(buf, { n: 0 });
    }
    const slot = this.slots.get(buf);
    if (slot) slot.n = n;
    this.pooled++;
    return new Uint8Array(buf, 0, n);
  }

  /** The file got `data`: if that is a whole packet of the pool, its buffer is free again. */
  written(data: Uint8Array): void {
    const buf = data.buffer as ArrayBuffer;
    const slot = this.slots.get(buf);
    if (!slot || slot.n === 0 || data.byteOffset !== 0 || data.byteLength !== slot.n) return;
    slot.n = 0;
    let k = MIN_CLASS;
    while (2 ** k < buf.byteLength) k++;
    (this.free[k] ??= []).push(buf);
  }

  /**
   * Makes mediabunny's encoders copy their chunks into this pool until the returned function is
   * called (mediabunny 1.66: its encoder wrappers call `EncodedPacket.fromEncodedChunk`; where a
   * version does not, nothing changes). One pool at a time: a worker runs one export.
   */
  install(): () => void {
    const original = EncodedPacket.fromEncodedChunk;
    EncodedPacket.fromEncodedChunk = (
      chunk: EncodedVideoChunk | EncodedAudioChunk,
      sideData?: EncodedPacketSideData,
    ) => {
      if (!(chunk instanceof EncodedVideoChunk || chunk instanceof EncodedAudioChunk))
        return original.call(EncodedPacket, chunk, sideData);
      const data = this.take(chunk.byteLength);
      chunk.copyTo(data);
      return new EncodedPacket(
        data,
        chunk.type,
        chunk.timestamp / 1e6,
        (chunk.duration ?? 0) / 1e6,
        undefined,
        undefined,
        sideData,
      );
    };
    return () => {
      EncodedPacket.fromEncodedChunk = original;
    };
  }
}
