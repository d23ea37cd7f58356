/**
 * Where an export's WebM goes while it is written: a file in the origin private file system
 * (OPFS), written through a sync access handle in the job worker, so that the page holds no
 * copy of it. The finished file is handed to the page as a disk-backed `File` for the download.
 *
 * Files live in one folder, `EXPORT_DIR`; the page deletes them a while after the download, on
 * cancel, before the next export, and (files left by a closed tab) when it opens.
 */
export const EXPORT_DIR = 'talkface-exports';

/** A fresh file name for one export. */
export function exportFileName(): string {
  return `export-${Date.now()}-${Math.random().toString(36).slice(2, 8)}.webm`;
}

export async function exportDir(create: boolean): Promise<FileSystemDirectoryHandle | null> {
  if (typeof navigator === 'undefined' || !navigator.storage?.getDirectory) return null;
  const root = await navigator.storage.getDirectory();
  try {
    return await root.getDirectoryHandle(EXPORT_DIR, { create });
  } catch {
    return null;
  }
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
