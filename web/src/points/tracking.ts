/**
 * The page's side of tracking: the job worker (points/track-video.ts: the face
 * detector, then the NCC tracker, frame by frame); the tracks go to the store,
 * the preview and the timeline. After a key frame changes only the frames around
 * it re-track (`track(mode, part)`), and the result is merged into the tracks.
 */
import { edgeValue, errText, fmt, modeValue } from '../app/dom';
import { clearCancelled, hideProgress, messageEl, say, showProgress } from '../app/messages';
import { player, timeline } from '../app/playback';
import { allKeys, jobs, setState, state, type Video } from '../app/store';
import { update } from '../app/view';
import { frameDetect } from '../detect/placement';
import type { TrackMode } from '../workers/engine';
import type { TrackArgs } from '../workers/job-protocol';
import { seek, showTracksInPreview } from '../media/frames';
import { CancelledError } from '../workers/rpc';
import { jobBridge } from '../workers/spawn';
import { planCompose, planWarning } from './compose-plan';
import { mergeTracks, type Key, type Tracks } from './keyframes';

/** A re-track after a key frame changed: the frames `[a, b)` and how the message names the change. */
export interface Retrack {
  range: [number, number];
  what: string;
}

/** Frames of `out` in its range where the detector found the face. */
function foundFrames(out: Tracks): number {
  const [a, b] = out.range ?? [0, out.states.length];
  let found = 0;
  for (let i = a; i < b; i++) found += out.found?.[i] ?? 0;
  return found;
}

function guidedNote(out: Tracks): string {
  if (out.mode !== 'guided') return '';
  const [a, b] = out.range ?? [0, out.states.length];
  const missed = b - a - foundFrames(out);
  return (
    (missed > 0 ? ` The face was not found on ${missed} frames.` : '') +
    ` The face detector guided ${out.guidedFrames} of ${out.states.length - 1} frames${out.reacquired ? ` (${out.reacquired} of them repairing a drift)` : ''}${out.guideRejected ? ` (${out.guideRejected} detections too far from the tracked mouth were ignored)` : ''}` +
    (out.headFollowed
      ? ", and the head's motion is taken out."
      : "; the head's motion could not be measured on the reference frame, so it is not taken out.")
  );
}

/** Runs the job worker; returns its output, and a note when guided mode fell back to robust. */
async function runJob(video: Video, mode: TrackMode, keys: Key[], range: [number, number] | undefined) {
  jobs.job = jobBridge();
  showProgress('track', { done: 0, total: video.info.frameCount }, 'tracking');
  const args: TrackArgs = {
    file: video.file,
    refIndex: state.refIndex,
    refPoints: state.refPoints!,
    mode,
    edge: edgeValue(),
    keys: keys.map((k) => ({ index: k.index, points: k.points.slice() })),
    range,
  };
  const t0 = performance.now();
  const out: Tracks = await jobs.job.call('track', args, { onProgress: (p) => showProgress('track', p, 'tracking') });
  if (state.video !== video) throw new CancelledError();
  const dbg = (window as unknown as { talkfaceDebug?: Record<string, unknown> }).talkfaceDebug;
  if (dbg) {
    const seconds = (performance.now() - t0) / 1000;
    dbg.lastTrack = { mode: out.mode, seconds, frames: out.states.length, found: foundFrames(out), stages: out.stages };
  }
  const fallback = out.detectorProblem
    ? `The face detector cannot run here (${out.detectorProblem}), so the video model was tracked without guidance (robust).`
    : '';
  return { out, fallback };
}

function report(out: Tracks, secs: number, fallback: string, part?: Retrack): void {
  const n = out.states.length;
  if (part) {
    const [a, b] = part.range;
    say('info', `${part.what}: frames ${a + 1}–${b} tracked again in ${fmt(secs)} s. ${fallback}`.trim());
    return;
  }
  const [a, b] = out.range ?? [0, n];
  const lost = b - a - out.decoded;
  const guided = guidedNote(out);
  if (lost > 0)
    say(
      'warning',
      `Tracked ${n} frames, but ${lost} could not be decoded and repeat their neighbour's points.${guided}`,
    );
  else if (fallback) say('warning', `Tracked ${n} frames in ${fmt(secs)} s. ${fallback}`);
  else
    say(
      'info',
      `Tracked ${n} frames in ${fmt(secs)} s.${guided} Scrub the timeline to check the points, then play or download.`,
    );
}

/** Puts new tracks in the store, the preview and the timeline; the safe compose plan follows. */
export function setTracks(t: Tracks | null): void {
  setState({ tracks: t });
  showTracksInPreview();
  planCompose(t, (p) => {
    showTracksInPreview();
    const warning = p && state.video ? planWarning(p, state.video.info.fps || 30) : '';
    // After the tracking report (the plan comes later): both stay on screen.
    if (warning) say('warning', `${messageEl.textContent ? `${messageEl.textContent} ` : ''}${warning}`);
  });
  timeline.series = t;
  timeline.keys = allKeys().map((k) => k.index);
  timeline.render();
}

/**
 * Tracks the video model. `only`: this mode instead of the Tracking menu's (the
 * built-in example tracks as `robust`). `part`: only its frames, in the mode of
 * the tracks the page holds, merged into them.
 */
export async function track(only?: TrackMode, part?: Retrack): Promise<void> {
  if (!state.video || state.busy) return;
  if (part && !state.tracks) part = undefined;
  if (!state.refPoints && frameDetect.running) {
    await frameDetect.running;
    if (!state.video || state.busy) return;
  }
  if (!state.refPoints) {
    say(
      'warning',
      `Place the 26 points on the reference frame first: “Box around lips” on the video model, then adjust; or load its points file.`,
    );
    return;
  }
  clearCancelled();
  player.pause();
  const t0 = performance.now();
  setState({ busy: 'track' });
  update();
  const keys = allKeys();
  try {
    const mode = part ? state.tracks!.mode : (only ?? modeValue());
    const { out, fallback } = await runJob(state.video, mode, keys, part?.range);
    if (!part && out.mode === 'guided' && foundFrames(out) === 0) {
      setTracks(null);
      say(
        'error',
        'No face was found in the video model, so nothing was tracked: use a clip in which the face is visible and turned to the camera (or, to track the points you placed anyway, choose robust in the Tracking menu).',
      );
      return;
    }
    const n = out.states.length;
    setTracks(mergeTracks(part ? state.tracks : null, out, part?.range ?? [0, n], keys));
    report(out, (performance.now() - t0) / 1000, fallback, part);
  } catch (e) {
    const cancelled = e instanceof CancelledError;
    if (part && state.tracks) {
      // The key stays; the frames around it keep their old points until the next tracking.
      setTracks(mergeTracks(state.tracks, state.tracks, [0, 0], keys));
      const [a, b] = part.range;
      const why = cancelled ? 'cancelled' : `failed (${errText(e)})`;
      say(
        cancelled ? 'info' : 'error',
        `${part.what}, but tracking frames ${a + 1}–${b} again ${why}: they keep their old points until you track again.`,
      );
    } else if (cancelled) say('info', 'Tracking cancelled.');
    else say('error', `Tracking failed: ${errText(e)}`);
  } finally {
    jobs.job?.terminate();
    jobs.job = null;
    setState({ busy: null });
    hideProgress();
    update();
    void seek(state.current, true);
  }
}
