/** The tracks JSON on the page (format `talkface.tracks/1`, tracks-format.ts): download, and load instead of tracking. */
import { $, baseName, download, errText } from '../app/dom';
import { editors } from '../app/editors';
import { say } from '../app/messages';
import { allKeys, setState, state } from '../app/store';
import { update } from '../app/view';
import { hideDetectChip, userChanged } from '../detect/placement';
import { applyFramePoints, pushComposer } from '../media/frames';
import { doubtfulRuns } from './confidence';
import { keyAt } from './keyframes';
import { parseTracksFile, tracksDocument, type Clip } from './tracks-format';
import { setTracks } from './tracking';

function clip(): Clip | null {
  const v = state.video?.info;
  return v ? { width: v.width, height: v.height, frameCount: v.frameCount, fps: v.fps } : null;
}

export function tracksJson(): void {
  const c = clip();
  if (!state.tracks || !state.video || !state.model || !c) return;
  const doc = tracksDocument(state.tracks, state.model.names, c, state.refIndex, allKeys());
  download(new Blob([JSON.stringify(doc)], { type: 'application/json' }), `${baseName(state.video.name)}.tracks.json`);
}

/** Whether `text` looks like a tracks file rather than a points file (so a dropped JSON goes to the right reader). */
export function looksLikeTracks(text: string, name: string): boolean {
  if (/\.tracks\.json$/i.test(name)) return true;
  try {
    const d = JSON.parse(text) as Record<string, unknown>;
    return (typeof d.format === 'string' && d.format.startsWith('talkface.tracks')) || Array.isArray(d.frames);
  } catch {
    return false;
  }
}

/**
 * Loads a tracks file for the video model shown: its frames, keys and reference
 * frame replace the tracks (no tracking). A file for another clip, or not a
 * tracks file, is refused with a message and nothing changes.
 */
export async function loadTracksFile(file: File): Promise<boolean> {
  const c = clip();
  if (!state.model) return false;
  if (!c) {
    say('warning', `Load the video model before its tracks file (${file.name}).`);
    return false;
  }
  if (state.busy) {
    say('warning', 'Wait for the current job to finish (or cancel it) before loading tracks.');
    return false;
  }
  let got;
  try {
    got = parseTracksFile(await file.text(), state.model.names, c);
  } catch (e) {
    say('error', `${file.name}: ${errText(e)}`);
    return false;
  }
  const ref = keyAt(got.keys, got.refIndex)!;
  userChanged('frame');
  hideDetectChip('frame');
  setState({ refIndex: got.refIndex, refPoints: ref.points, keys: got.keys.filter((k) => k !== ref) });
  editors.frame.clearHistory();
  $<HTMLSelectElement>('mode-select').value = got.tracks.mode;
  setTracks(got.tracks);
  applyFramePoints(state.current);
  pushComposer();
  update();
  const runs = doubtfulRuns(got.tracks.confidence);
  const doubt = got.tracks.confidence
    ? ` ${runs.length ? `${runs.length} doubtful stretch${runs.length > 1 ? 'es' : ''} marked on the timeline (n jumps to the next)` : 'No frame is doubtful'}.`
    : '';
  say(
    'info',
    `Loaded the tracks of ${c.frameCount} frames from ${file.name} (reference frame ${got.refIndex + 1}, ${got.keys.length} key frame${got.keys.length > 1 ? 's' : ''}, mode ${got.tracks.mode}); nothing was tracked.${doubt}`,
  );
  return true;
}
