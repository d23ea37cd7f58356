/**
 * The page's side of tracking: the job worker (points/track-video.ts, the face
 * detector and the NCC tracker frame by frame); the tracks go to the store, the
 * preview and the timeline.
 */
import { edgeValue, errText, fmt, modeValue } from '../app/dom';
import { clearCancelled, hideProgress, say, showProgress } from '../app/messages';
import { player, timeline } from '../app/playback';
import { jobs, setState, state } from '../app/store';
import { update } from '../app/view';
import { frameDetect } from '../detect/placement';
import type { TrackMode } from '../workers/engine';
import { seek, showTracksInPreview } from '../media/frames';
import { CancelledError } from '../workers/rpc';
import { jobBridge } from '../workers/spawn';

/** `only`: this mode instead of the Tracking menu's (the built-in example tracks as `robust`). */
export async function track(only?: TrackMode): Promise<void> {
  if (!state.video || state.busy) return;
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
  const mode = only ?? modeValue();
  try {
    jobs.job = jobBridge();
    const video = state.video;
    showProgress('track', { done: 0, total: video.info.frameCount }, 'tracking');
    const out = await jobs.job.call(
      'track',
      { file: video.file, refIndex: state.refIndex, refPoints: state.refPoints, mode, edge: edgeValue() },
      { onProgress: (p) => showProgress('track', p, 'tracking') },
    );
    if (state.video !== video) throw new CancelledError();
    const n = out.states.length;
    const found = out.found.reduce((s, f) => s + f, 0);
    if (out.mode === 'guided' && found === 0) {
      setState({ tracks: null });
      timeline.series = null;
      say(
        'error',
        'No face was found in the video model, so nothing was tracked: use a clip in which the face is visible and turned to the camera (or, to track the points you placed anyway, choose robust in the Tracking menu).',
      );
      return;
    }
    setState({ tracks: out });
    showTracksInPreview();
    timeline.series = out;
    const secs = (performance.now() - t0) / 1000;
    const dbg = (window as unknown as { talkfaceDebug?: Record<string, unknown> }).talkfaceDebug;
    if (dbg) dbg.lastTrack = { mode: out.mode, seconds: secs, frames: n, found, stages: out.stages };
    const lost = out.range[1] - out.range[0] - out.decoded;
    const missed = out.mode === 'guided' && found < n ? ` The face was not found on ${n - found} frames.` : '';
    const fallback = out.detectorProblem
      ? `The face detector cannot run here (${out.detectorProblem}), so the video model was tracked without guidance (robust).`
      : '';
    const guided =
      out.mode === 'guided'
        ? `${missed} The face detector guided ${out.guidedFrames} of ${n - 1} frames${out.guideRejected ? ` (${out.guideRejected} detections too far from the tracked mouth were ignored)` : ''}` +
          (out.headFollowed
            ? ", and the head's motion is taken out."
            : "; the head's motion could not be measured on the reference frame, so it is not taken out.")
        : '';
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
  } catch (e) {
    if (e instanceof CancelledError) say('info', 'Tracking cancelled.');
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
