/**
 * The page's side of tracking: guided mode's detector pass (detect/guide-pass.ts)
 * first, then the job worker (points/track-video.ts); the tracks go to the store,
 * the preview and the timeline.
 */
import { edgeValue, errText, fmt, modeValue } from '../app/dom';
import { clearCancelled, hideProgress, say, showProgress } from '../app/messages';
import { player, timeline } from '../app/playback';
import { jobs, setState, state } from '../app/store';
import { update } from '../app/view';
import { detectEveryFrame, GuideUnavailableError } from '../detect/guide-pass';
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
  let mode = only ?? modeValue();
  let guide: Float32Array | undefined;
  let guideRigid: Float32Array | undefined;
  let fallback = '';
  try {
    if (mode === 'guided') {
      const video = state.video;
      showProgress('track', { done: 0, total: video.info.frameCount }, 'finding the face in every frame');
      jobs.guiding = detectEveryFrame(video.file, (done, total) =>
        showProgress('track', { done, total }, 'finding the face in every frame'),
      );
      try {
        const g = await jobs.guiding.result;
        if (g.found === 0) {
          mode = 'robust';
          fallback = 'The face detector found no face in the video model, so it was tracked without guidance (robust).';
        } else {
          guide = g.points;
          guideRigid = g.rigid;
        }
      } catch (e) {
        if (!(e instanceof GuideUnavailableError)) throw e;
        mode = 'robust';
        fallback = `The face detector cannot run here (${e.message}), so the video model was tracked without guidance (robust).`;
      } finally {
        jobs.guiding = null;
      }
      if (state.video !== video) throw new CancelledError();
    }
    jobs.job = jobBridge();
    showProgress('track', { done: 0, total: state.video.info.frameCount }, 'tracking');
    const out = await jobs.job.call(
      'track',
      {
        file: state.video.file,
        refIndex: state.refIndex,
        refPoints: state.refPoints,
        mode,
        edge: edgeValue(),
        guide,
        guideRigid,
      },
      {
        transfer: guide && guideRigid ? [guide.buffer, guideRigid.buffer] : [],
        onProgress: (p) => showProgress('track', p, 'tracking'),
      },
    );
    setState({ tracks: out });
    showTracksInPreview();
    timeline.series = out;
    const secs = (performance.now() - t0) / 1000;
    const lost = out.states.length - out.decoded;
    const guided =
      out.mode === 'guided'
        ? ` The face detector guided ${out.guidedFrames} of ${out.states.length - 1} frames${out.guideRejected ? ` (${out.guideRejected} detections too far from the tracked mouth were ignored)` : ''}` +
          (out.headFollowed
            ? ", and the head's motion is taken out."
            : "; the head's motion could not be measured on the reference frame, so it is not taken out.")
        : '';
    if (lost > 0)
      say(
        'warning',
        `Tracked ${out.states.length} frames, but ${lost} could not be decoded and repeat their neighbour's points.${guided}`,
      );
    else if (fallback) say('warning', `Tracked ${out.states.length} frames in ${fmt(secs)} s. ${fallback}`);
    else
      say(
        'info',
        `Tracked ${out.states.length} frames in ${fmt(secs)} s.${guided} Scrub the timeline to check the points, then play or download.`,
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
