/**
 * The page's side of the WebM export: hands the job worker the photo, the
 * points and a channel to the tracks (track-feed.ts), then downloads the file
 * it wrote (OPFS, export-store.ts) and deletes it later.
 */
import { baseName, download, edgeValue, errText, fmt, hEdgeValue } from '../app/dom';
import { editors } from '../app/editors';
import { clearCancelled, hideProgress, say, showProgress } from '../app/messages';
import { player } from '../app/playback';
import { jobs, setState, state } from '../app/store';
import { update } from '../app/view';
import { photoDetect } from '../detect/placement';
import type { ExportArgs } from '../workers/job-protocol';
import { CancelledError } from '../workers/rpc';
import { jobBridge } from '../workers/spawn';
import { exportFileName, removeExportFile } from './export-store';
import { serveTracks } from './track-feed';
import { currentPlan } from '../points/compose-plan';

/** Export files kept for a download in progress: deleted this long after the download starts. */
export const EXPORT_KEEP_MS = 120_000;
/** The export file being written or downloaded (see export-store.ts); kept out of every sweep. */
export const liveExports = new Set<string>();

export async function exportVideo(): Promise<void> {
  clearCancelled();
  if (photoDetect.running) await photoDetect.running;
  if (!state.video || !state.photo || !state.tracks || state.busy) return;
  if (!editors.photo.points) return say('warning', 'Place the points on the photo first.');
  if (!state.refPoints) return say('warning', 'Place the points on the reference frame first.');
  player.pause();
  setState({ busy: 'export' });
  update();
  const n = state.video.info.frameCount;
  showProgress('export', { done: 0, total: n }, 'exporting');
  // The last export's file goes now (its download has long started); this one streams to disk.
  for (const old of liveExports) void removeExportFile(old);
  liveExports.clear();
  const outName = exportFileName();
  liveExports.add(outName);
  jobs.job = jobBridge();
  const name = `${baseName(state.photo.name)}-talking.webm`;
  let done = false;
  let stopTracks: (() => void) | null = null;
  try {
    const photo = { rgba: state.photo.rgba.slice(), width: state.photo.width, height: state.photo.height };
    // The tracks stay here: the worker asks for them chunk by chunk (track-feed.ts). It composes
    // the safe plan (compose-plan.ts): doubtful frames held, frames without a face eased.
    const tracks0 = state.tracks;
    const plan = await currentPlan();
    if (state.tracks !== tracks0) throw new CancelledError();
    const served = serveTracks(plan?.points ?? tracks0.points, tracks0.head);
    stopTracks = served.stop;
    const { tracks } = served;
    const r = await jobs.job.call(
      'export',
      {
        file: state.video.file,
        photo,
        photoPoints: editors.photo.points.slice(),
        refPoints: state.refPoints.slice(),
        tracks,
        edge: edgeValue(),
        hEdge: hEdgeValue(),
        outName,
        info: state.video.info,
      } satisfies ExportArgs,
      { transfer: [photo.rgba.buffer, tracks.port], onProgress: (p) => showProgress('export', p, 'exporting') },
    );
    // A disk-backed File (OPFS) when the worker could stream to disk, else the bytes themselves.
    download(r.file ?? new Blob([r.buffer as ArrayBuffer], { type: 'video/webm' }), name);
    done = true;
    if (r.file)
      setTimeout(() => {
        if (liveExports.delete(outName)) void removeExportFile(outName);
      }, EXPORT_KEEP_MS);
    const dbg = (window as unknown as { talkfaceDebug?: Record<string, unknown> }).talkfaceDebug;
    if (dbg) {
      dbg.lastExport = {
        fps: r.fps,
        frames: r.frames,
        bytes: r.bytes,
        sink: r.sink,
        outName: r.file ? outName : null,
        stages: r.stages,
        copyFallback: r.copyFallback,
      };
    }
    const notes = [...r.notes];
    const msg = `Downloaded ${name}: ${r.frames} frames, ${r.codec.toUpperCase()}${r.audio ? ' + Opus' : ', no audio'}, encoded at ${fmt(r.fps)} frames/s (compositing ${fmt(r.composeMsPerFrame)} ms a frame).`;
    say(notes.length ? 'warning' : 'info', notes.length ? `${msg} ${notes.join(' ')}` : msg);
  } catch (e) {
    if (e instanceof CancelledError) say('info', 'Export cancelled.');
    else say('error', `Export failed: ${errText(e)}`);
  } finally {
    jobs.job?.terminate();
    jobs.job = null;
    stopTracks?.();
    if (!done) {
      // Cancelled or failed: the partial file goes (the terminated worker may hold it a moment).
      liveExports.delete(outName);
      void removeExportFile(outName);
    }
    setState({ busy: null });
    hideProgress();
    update();
  }
}
