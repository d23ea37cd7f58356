/**
 * Where an export's WebM goes while it is written: a file in the origin private file system
 * (OPFS), written through a sync access handle in the job worker, so that the page holds no
 * copy of it. The finished file is handed to the page as a disk-backed `File` for the download.
 *
 * Files live in one folder, `EXPORT_DIR`; the page deletes them a while after the download, on
 * cancel, before the next export, and (files left by a closed tab) when it opens.
 */
import type { StreamTargetChunk } from 'mediabunny';

export const EXPORT_DIR = 'talkface-exports';

/** A fresh file name for one export. */
export function exportFileName(): string {
  return `export-${Date.now()}-${Math.random().toString(36).slice(2, 8)}.webm`;
}

async function exportDir(create: boolean): Promise<FileSystemDirectoryHandle | null> {
  if (typeof navigator === 'undefined' || !navigator.storage?.getDirectory) return null;
  const root = await navigator.storage.getDirectory();
  try {
    return await root.getDirectoryHandle(EXPORT_DIR, { create });
  } catch {
    return null;
  }
}

/** The open export file, worker side. */
export interface ExportFile {
  /** What mediabunny's StreamTarget writes into: each chunk at its own position. */
  writable: WritableStream<StreamTargetChunk>;
  /** Bytes in the file (the furthest position written). */
  readonly size: number;
  /** Flushes and closes the file; the disk-backed File to download. */
  finish(): Promise<File>;
  /** Closes and deletes the file (an export that failed). */
  discard(): Promise<void>;
}

/**
 * Creates `name` in the export folder for writing (Web Worker only: sync access handles exist
 * only there). Null when this browser or context has no OPFS (e.g. a page not served from a
 * secure origin): the caller keeps the file in memory instead.
 */
export async function createExportFile(name: string): Promise<ExportFile | null> {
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
  let size = 0;
  let open = true;
  const close = () => {
    if (!open) return;
    open = false;
    access.flush();
    access.close();
  };
  // The muxer's chunks are written through one reused buffer: an ArrayBuffer once handed to the
  // browser (here `write`) is freed only by a full GC, so handing it each fresh chunk kept every
  // written byte alive until then (issue 5, bench/results/issue5-memory5.md).
  const staging = new Uint8Array(256 << 10);
  const writable = new WritableStream<StreamTargetChunk>({
    write(chunk) {
      // The muxer goes back to fill in sizes and the cues: every chunk says where it belongs.
      let done = 0;
      while (done < chunk.data.byteLength) {
        const len = Math.min(staging.byteLength, chunk.data.byteLength - done);
        staging.set(chunk.data.subarray(done, done + len));
        const n = access.write(staging.subarray(0, len), { at: chunk.position + done });
        if (n <= 0) throw new Error('could not write the exported video to disk (is the disk full?)');
        done += n;
      }
      size = Math.max(size, chunk.position + done);
    },
  });
  return {
    writable,
    get size() {
      return size;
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

/**
 * Deletes `name` from the export folder. A worker that was just terminated may still hold the
 * file's lock for a moment: retried for up to about 2 s. Never throws.
 */
export async function removeExportFile(name: string): Promise<boolean> {
  for (let attempt = 0; attempt < 20; attempt++) {
    try {
      const dir = await exportDir(false);
      if (!dir) return true;
      await dir.removeEntry(name);
      return true;
    } catch (e) {
      if (e instanceof DOMException && e.name === 'NotFoundError') return true;
      await new Promise((r) => setTimeout(r, 100));
    }
  }
  return false;
}

/** Deletes the export files older than `maxAgeMs` except `keep` (an export or download in progress). */
export async function sweepExportFiles(maxAgeMs: number, keep: ReadonlySet<string> = new Set()): Promise<void> {
  try {
    const dir = await exportDir(false);
    if (!dir) return;
    const now = Date.now();
    const old: string[] = [];
    for await (const [name, h] of dir as unknown as AsyncIterable<[string, FileSystemHandle]>) {
      if (keep.has(name) || h.kind !== 'file') continue;
      const born = Number(/^export-(\d+)-/.exec(name)?.[1] ?? 0);
      if (now - born >= maxAgeMs) old.push(name);
    }
    for (const name of old) await removeExportFile(name);
  } catch {
    // no OPFS here, or it went away: nothing to clean
  }
}

/** Names in the export folder (tests and the bench look at it). */
export async function listExportFiles(): Promise<string[]> {
  const dir = await exportDir(false);
  if (!dir) return [];
  const names: string[] = [];
  for await (const [name] of dir as unknown as AsyncIterable<[string, FileSystemHandle]>) names.push(name);
  return names;
}
