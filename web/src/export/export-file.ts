/**
 * The export's WebM file in OPFS, written by the job worker through a sync
 * access handle (Web Worker only), every chunk at its position. The folder and
 * its clean-up are export-store.ts.
 */
import { Target } from 'mediabunny';
import { exportDir, removeExportFile } from './export-store';

/** The open export file, worker side. */
export interface ExportFile {
  /** What mediabunny's muxer writes into (an `Output`'s target). */
  target: Target;
  /** Bytes in the file (the furthest position written). */
  readonly size: number;
  /** Flushes and closes the file; the disk-backed File to download. */
  finish(): Promise<File>;
  /** Closes and deletes the file (an export that failed). */
  discard(): Promise<void>;
}

/** Bytes of the staging buffer (a cluster of the muxer, ≈ 2 s of media, is written in one piece or a few). */
const STAGING = 256 << 10;

/**
 * The file's writes, staged in one reused buffer. Each write is copied at once (mediabunny reuses
 * some of the arrays it writes from); writes that continue or overwrite the staged range land in
 * it, any other write first flushes it, so the file sees every byte in the order it was written.
 */
class StagedFile {
  private staging = new Uint8Array(STAGING);
  /** The staged range: [at, at + len) of the file. */
  private at = 0;
  private len = 0;
  size = 0;

  constructor(private access: FileSystemSyncAccessHandle) {}

  write(data: Uint8Array, pos: number): void {
    const n = data.byteLength;
    if (!(this.len > 0 && pos >= this.at && pos <= this.at + this.len && pos + n <= this.at + STAGING)) {
      this.flush();
      this.at = pos;
    }
    if (n <= STAGING) {
      this.staging.set(data, pos - this.at);
      this.len = Math.max(this.len, pos + n - this.at);
    } else {
      // Larger than the buffer (a huge packet): through it piece by piece.
      for (let done = 0; done < n;) {
        const k = Math.min(STAGING, n - done);
        this.staging.set(data.subarray(done, done + k));
        this.put(k, pos + done);
        done += k;
      }
    }
    this.size = Math.max(this.size, pos + n);
  }

  flush(): void {
    if (this.len > 0) this.put(this.len, this.at);
    this.len = 0;
  }

  /** The first `len` staged bytes to the file at `at`. */
  private put(len: number, at: number): void {
    for (let done = 0; done < len;) {
      const n = this.access.write(this.staging.subarray(done, len), { at: at + done });
      if (n <= 0) throw new Error('could not write the exported video to disk (is the disk full?)');
      done += n;
    }
  }
}

/**
 * The export file as a mediabunny target, with no buffer of its own per write. mediabunny's
 * `StreamTarget` copied every write (`slice`), joined each flush's writes into a fresh array and
 * handed that to a `WritableStream`: a buffer passed through the browser's stream is freed only by a
 * full GC, which in the export worker comes ≈ 10 s into an export, so ≈ 3 KB a frame piled up until
 * then (docs/decisions/006-export-memory.md). This implements `Target`'s internal members
 * (mediabunny 1.66, target.ts: `_start`, `_write`, `_flush`, `_finalize`, `_release`; pinned in
 * package.json) and copies each write into the staging buffer at once.
 */
class OpfsTarget extends Target {
  constructor(
    private file: StagedFile,
    private written?: (data: Uint8Array) => void,
  ) {
    super();
  }

  _start(): void {}

  _write(data: Uint8Array, pos: number): void {
    this.file.write(data, pos);
    this.written?.(data);
  }

  async _flush(): Promise<void> {}

  async _finalize(): Promise<void> {
    this.file.flush();
    (this as unknown as { _emit(event: 'finalized'): void })._emit('finalized');
  }

  async _release(): Promise<void> {}
}

/**
 * Creates `name` in the export folder for writing (Web Worker only: sync access handles exist
 * only there). Null when this browser or context has no OPFS (e.g. a page not served from a
 * secure origin): the caller keeps the file in memory instead. `written` is told of every array
 * the muxer writes, once it has been copied (packet-pool.ts).
 */
export async function createExportFile(name: string, written?: (data: Uint8Array) => void): Promise<ExportFile | null> {
  let handle: FileSystemFileHandle;
  let access: FileSystemSyncAccessHandle;
  try {
    const dir = await exportDir(true);
    if (!dir) return null;
    handle = await dir.getFileHandle(name, { create: true });
    if (typeof handle.createSyncAccessHandle !== 'function') return null;
    access = await handle.createSyncAccessHandle();
  } catch {
    return null;
  }
  access.truncate(0);
  const file = new StagedFile(access);
  let open = true;
  const close = () => {
    if (!open) return;
    open = false;
    try {
      file.flush();
    } finally {
      access.flush();
      access.close();
    }
  };
  return {
    target: new OpfsTarget(file, written),
    get size() {
      return file.size;
    },
    async finish() {
      close();
      return handle.getFile();
    },
    async discard() {
      try {
        close();
      } catch {
        // already unusable
      }
      await removeExportFile(name);
    },
  };
}
