/**
 * The page's side of tracking: guided mode's detector pass (detect/guide-pass.ts)
 * first, then the job worker (points/track-video.ts); the tracks go to the store,
 * the preview and the timeline. After a key frame changes only the frames around
 * it re-track (`track(mode, part)`), and the result is merged into the tracks.
 */
import { edgeValue, errText, fmt, modeValue } from '../app/dom';
import { clearCancelled, hideProgress, messageEl, say, showProgress } from '../app/messages';
import { player, timeline } from '../app/playback';
import { allKeys, jobs, setState, state, type Video } from '../app/store';
import { update } from '../app/view';
import { detectEveryFrame, GuideUnavailableError } from '../detect/guide-pass';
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

/** The job's arguments with the key frames: `keys` constrain the track, only `range` is tracked. */
type KeyedTrackArgs = TrackArgs & { keys?: { index: number; points: Float32Array }[]; range?: [number, number] };

/** The last detector pass (guided mode), kept for re-tracks after key edits on the same video model. */
let guideCache: { video: Video; points: Float32Array; rigid: Float32Array } | null = null;

/** Guided mode's detector pass on every frame (cached per video model); null: none usable, with the reason. */
async function guidePass(video: Video): Promise<{ points: Float32Array; rigid: Float32Array } | string> {
  if (guideCache?.video === video) return guideCache;
  showProgress('track', { done: 0, total: video.info.frameCount }, 'finding the face in every frame');
  jobs.guiding = detectEveryFrame(video.file, (done, total) =>
    showProgress('track', { done, total }, 'finding the face in every frame'),
  );
  try {
    const g = await jobs.guiding.result;
    if (g.found === 0)
      return 'The face detector found no face in the video model, so it was tracked without guidance (robust).';
    guideCache = { video, points: g.points, rigid: g.rigid };
    return guideCache;
  } catch (e) {
    if (!(e instanceof GuideUnavailableError)) throw e;
    return `The face detector cannot run here (${e.message}), so the video model was tracked without guidance (robust).`;
  } finally {
    jobs.guiding = null;
  }
}

function guidedNote(out: Tracks): string {
  if (out.mode !== 'guided') return '';
  return (
    ` The face detector guided ${out.guidedFrames} of ${out.states.length - 1} frames${out.guideRejected ? ` (${out.guideRejected} detections too far from the tracked mouth were ignored)` : ''}` +
    (out.headFollowed
      ? ", and the head's motion is taken out."
      : "; the head's motion could not be measured on the reference frame, so it is not taken out.")
  );
}

/** Runs the job worker; returns its output. */
async function runJob(video: Video, mode: TrackMode, keys: Key[], range: [number, number] | undefined) {
  let guide: Float32Array | undefined;
  let guideRigid: Float32Array | undefined;
  let fallback = '';
  if (mode === 'guided') {
    const g = await guidePass(video);
    if (state.video !== video) throw new CancelledError();
    if (typeof g === 'string') {
      mode = 'robust';
      fallback = g;
    } else {
      guide = g.points.slice();
      guideRigid = g.rigid.slice();
    }
  }
  jobs.job = jobBridge();
  showProgress('track', { done: 0, total: video.info.frameCount }, 'tracking');
  const args: KeyedTrackArgs = {
    file: video.file,
    refIndex: state.refIndex,
    refPoints: state.refPoints!,
    mode,
    edge: edgeValue(),
    guide,
    guideRigid,
    keys: keys.map((k) => ({ index: k.index, points: k.points.slice() })),
    range,
  };
  const out: Tracks = await jobs.job.call('track', args, {
    transfer: guide && guideRigid ? [guide.buffer, guideRigid.buffer] : [],
    onProgress: (p) => showProgress('track', p, 'tracking'),
  });
  return { out, fallback };
}

function report(out: Tracks, secs: number, fallback: string, part?: Retrack): void {
  const n = out.states.length;
  if (part) {
    const [a, b] = part.range;
    say('info', `${part.what}: frames ${a + 1}–${b} tracked again in ${fmt(secs)} s. ${fallback}`.trim());
    return;
  }
  const lost = n - out.decoded;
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
