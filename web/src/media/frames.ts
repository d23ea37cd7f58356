/**
 * The frame shown: decoded by the media worker (one request at a time, the
 * newest waiting), the points on it (the reference frame's, else the tracked
 * ones), the talking photo beside it, and what the display compositor uses.
 */
import { $, edgeValue, errText, hEdgeValue } from '../app/dom';
import { editors, resultCanvas } from '../app/editors';
import { say } from '../app/messages';
import { player, timeline } from '../app/playback';
import { frameEditable } from '../app/keys';
import { allKeys, jobs, setState, state } from '../app/store';
import { update } from '../app/view';
import { serveTracks } from '../export/track-feed';
import { composePoints } from '../points/compose-plan';
import { keyAt } from '../points/keyframes';
import type { FrameReply } from '../workers/media-protocol';
import { CancelledError } from '../workers/rpc';

/** What this module keeps between calls. */
const view = {
  /** A frame request is with the media worker. */
  inFlight: false,
  /** The newest frame asked for meanwhile. */
  pending: null as number | null,
  /** The bitmaps shown (closed when replaced). */
  frame: null as ImageBitmap | null,
  result: null as ImageBitmap | null,
  /** `pushComposer`'s debounce. */
  composerTimer: 0,
  /** Closes the channel the media worker reads the tracks from (see `showTracksInPreview`). */
  stopTracks: null as (() => void) | null,
};

/** Shows frame i (coalesces requests while one is being decoded). */
export async function seek(i: number, force = false): Promise<void> {
  if (!state.video || !jobs.media) return;
  const n = state.video.info.frameCount;
  i = Math.max(0, Math.min(n - 1, Math.round(i)));
  if (i === state.current && !force && editors.frame.imageWidth) {
    // still refresh the result (points may have changed)
  }
  setState({ current: i });
  updateFrameUi();
  if (view.inFlight) {
    view.pending = i;
    return;
  }
  view.inFlight = true;
  try {
    const bridge = jobs.media;
    const r = await bridge.call('frame', { index: i });
    if (bridge === jobs.media) showFrame(r);
  } catch (e) {
    if (!(e instanceof CancelledError)) say('error', `Frame ${i + 1}: ${errText(e)}`);
  } finally {
    view.inFlight = false;
  }
  if (view.pending !== null) {
    const p = view.pending;
    view.pending = null;
    await seek(p, true);
  }
}

export function showFrame(r: FrameReply): void {
  if (!state.video) return;
  view.frame?.close();
  view.frame = r.frame;
  editors.frame.setImage(r.frame, state.video.info.width, state.video.info.height, true);
  applyFramePoints(r.index);
  drawResult(r.result);
  if (r.composeError !== undefined) {
    const list = $('result-problems');
    list.textContent = '';
    if (r.composeError) {
      const li = document.createElement('li');
      li.textContent = `The talking photo cannot be made with these points: ${r.composeError}`;
      list.append(li);
    }
  }
}

export function applyFramePoints(i: number): void {
  editors.frame.setEditable(frameEditable());
  const key = i === state.refIndex ? null : keyAt(state.keys, i);
  if (i === state.refIndex) editors.frame.setPoints(state.refPoints, false);
  else if (key && state.tracks) editors.frame.setPoints(key.points, false);
  else if (state.tracks) editors.frame.setPoints(state.tracks.points.subarray(i * 52, i * 52 + 52), false);
  else editors.frame.setPoints(null, false);
}

export function drawResult(bmp: ImageBitmap | null): void {
  const stage = $('result-stage');
  view.result?.close();
  view.result = bmp;
  const src: CanvasImageSource | null = bmp ?? state.photo?.bitmap ?? null;
  const c = resultCanvas.getContext('2d')!;
  const r = resultCanvas.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  resultCanvas.width = Math.max(1, Math.round(r.width * dpr));
  resultCanvas.height = Math.max(1, Math.round(r.height * dpr));
  c.clearRect(0, 0, resultCanvas.width, resultCanvas.height);
  if (!src || !state.photo) {
    stage.classList.remove('has-image');
    return;
  }
  stage.classList.add('has-image');
  stage.style.setProperty('--aspect', `${state.photo.width} / ${state.photo.height}`);
  const k = Math.min(resultCanvas.width / state.photo.width, resultCanvas.height / state.photo.height);
  const w = state.photo.width * k;
  const h = state.photo.height * k;
  c.drawImage(src, (resultCanvas.width - w) / 2, (resultCanvas.height - h) / 2, w, h);
}

export function updateFrameUi(): void {
  const n = state.video?.info.frameCount ?? 0;
  $<HTMLInputElement>('frame-slider').value = String(state.current);
  $('frame-label').textContent = n ? `${state.current + 1} / ${n}` : '– / –';
  const key = keyAt(state.keys, state.current);
  $('ref-label').textContent =
    `Reference frame: ${state.refIndex + 1}${state.current === state.refIndex ? ' (shown, editable)' : key ? ` · frame ${state.current + 1} is a key frame` : ''}`;
  $<HTMLButtonElement>('delete-key-button').disabled = !!state.busy || !key;
  $<HTMLButtonElement>('set-ref-button').disabled = !state.video || state.current === state.refIndex || !!state.busy;
  timeline.current = state.current;
  timeline.reference = state.refIndex;
  timeline.keys = allKeys().map((k) => k.index);
  timeline.render();
}

/** Tells the media worker which points the display compositor uses (debounced). */
export function pushComposer(): void {
  clearTimeout(view.composerTimer);
  view.composerTimer = window.setTimeout(() => {
    if (!jobs.media) return;
    const ok = state.photo && editors.photo.points && state.refPoints;
    jobs.media.send(
      'setComposer',
      ok
        ? {
            photoPoints: editors.photo.points!.slice(),
            refPoints: state.refPoints!.slice(),
            refIndex: state.refIndex,
            edge: edgeValue(),
            hEdge: hEdgeValue(),
          }
        : null,
    );
    if (!player.playing) void seek(state.current, true);
  }, 60);
}

/**
 * Lets the media worker read the points to compose for `S.tracks` chunk by chunk (track-feed.ts), or tells it there are
 * none: the page keeps the only copy (5 minutes of tracks are ≈ 2 MB).
 */
export function showTracksInPreview(): void {
  view.stopTracks?.();
  view.stopTracks = null;
  if (!jobs.media) return;
  if (!state.tracks) {
    jobs.media.send('setTracks', null);
    return;
  }
  // What the preview composes: the safe plan once made (compose-plan.ts), the raw tracks until then.
  const served = serveTracks(composePoints(state.tracks), state.tracks.head);
  view.stopTracks = served.stop;
  jobs.media.send('setTracks', { tracks: served.tracks }, [served.tracks.port]);
}

export function invalidateTracks(): void {
  if (state.tracks) {
    setState({ tracks: null });
    showTracksInPreview();
  }
  timeline.series = null;
  timeline.render();
  update();
}
