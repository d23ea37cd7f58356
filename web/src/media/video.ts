/** The video model: read by a fresh media worker (replacing the last one), its first frame shown, its audio decoded for playback. */
import { $, errText, fmt } from '../app/dom';
import { editors } from '../app/editors';
import { hideProgress, say, showProgress } from '../app/messages';
import { player, timeline } from '../app/playback';
import { cancelJob, jobs, type MediaBridge, setState, state } from '../app/store';
import { update } from '../app/view';
import { autoPlace, resetDetect, sayFinding } from '../detect/placement';
import { CancelledError } from '../workers/rpc';
import { mediaBridge } from '../workers/spawn';
import { invalidateTracks, seek, showTracksInPreview } from './frames';
import type { VideoInfo } from './video-io';

export async function loadVideoFile(file: Blob, name: string, quiet = false): Promise<boolean> {
  if (state.busy && state.example) await cancelJob();
  if (state.busy) {
    say('warning', 'Wait for the current job to finish (or cancel it) before changing the video model.');
    return false;
  }
  player.pause();
  const next = mediaBridge();
  let info: VideoInfo;
  try {
    jobs.probing = next;
    showProgress('probe', null, 'reading video…');
    const r = await next.call('open', { file });
    info = r.info;
  } catch (e) {
    next.terminate();
    hideProgress();
    if (e instanceof CancelledError) say('info', 'Reading the video was cancelled.');
    else say('error', `“${name}”: ${errText(e)}`);
    return false;
  } finally {
    jobs.probing = null;
  }
  hideProgress();
  jobs.media?.terminate();
  jobs.media = next;
  jobs.media.on('frame', (d) => player.onFrame(d));
  jobs.media.on('ended', () => undefined);
  setState({ video: { file, name, info } });
  setState({ refIndex: 0 });
  setState({ refPoints: null, keys: [] });
  setState({ current: 0 });
  setState({ audio: null });
  invalidateTracks();
  editors.frame.clearHistory();
  editors.frame.setPoints(null, false);
  if (state.photo)
    jobs.media.send('setPhoto', {
      rgba: state.photo.rgba.slice(),
      width: state.photo.width,
      height: state.photo.height,
    });
  $('video-name').textContent = name;
  $('frame-dims').textContent =
    `${info.width}×${info.height} · ${info.frameCount} frames · ${fmt(info.fps)} fps${info.hasAudio ? '' : ' · no audio'}`;
  const slider = $<HTMLInputElement>('frame-slider');
  slider.max = String(info.frameCount - 1);
  slider.value = '0';
  timeline.frameCount = info.frameCount;
  timeline.reference = 0;
  timeline.current = 0;
  $('frame-stage').classList.add('has-image');
  // A new video model is shown fitted, not with the last one's zoom and pan.
  editors.frame.setImage(null, 0, 0);
  await seek(0, true);
  void loadAudio(jobs.media);
  resetDetect('frame');
  if (!quiet) {
    if (!info.timestampsValid)
      sayFinding(
        'frame',
        'warning',
        `The frames of “${name}” carry no usable timestamps (a broken file): talkface spaces its ${info.frameCount} frames at ${fmt(info.fps)} fps; seeking is slower. Re-encoding the file fixes this.`,
      );
    else if (info.truncatedFrom)
      sayFinding(
        'frame',
        'warning',
        `“${name}” looks truncated: its header announces ${fmt(info.truncatedFrom)} s but only ${fmt(info.duration)} s (${info.frameCount} frames) can be read. talkface uses what is there.`,
      );
    else if (!info.hasAudio)
      sayFinding('frame', 'warning', `Video model “${name}” has no audio: the talking photo will be silent.`);
    else if (!info.audioDecodable)
      sayFinding(
        'frame',
        'warning',
        `The audio of “${name}” (${info.audioCodec}) cannot be decoded in this browser: playback and export will be silent.`,
      );
    else
      sayFinding('frame', 'info', `Video model “${name}” loaded: ${info.frameCount} frames at ${fmt(info.fps)} fps.`);
    void autoPlace('frame', false);
  }
  (window as unknown as { talkfaceDebug: object }).talkfaceDebug = {
    frameCount: info.frameCount,
    fps: info.fps,
    hasAudio: info.hasAudio,
  };
  update();
  return true;
}

/** Frees an ArrayBuffer's memory at once (`ArrayBuffer.prototype.transfer` detaches it); no-op where unsupported. */
export function release(b: ArrayBuffer): void {
  (b as ArrayBuffer & { transfer?: (length: number) => ArrayBuffer }).transfer?.(0);
}

export async function loadAudio(bridge: MediaBridge): Promise<void> {
  if (!state.video?.info.hasAudio || !state.video.info.audioDecodable) return;
  try {
    const a = await bridge.call('audio');
    if (!a || bridge !== jobs.media || !a.channels.length || !a.channels[0].length) return;
    const buf = new AudioBuffer({
      length: a.channels[0].length,
      numberOfChannels: a.channels.length,
      sampleRate: a.sampleRate,
    });
    a.channels.forEach((ch, i) => buf.copyToChannel(ch as Float32Array<ArrayBuffer>, i));
    // The track now lives in the AudioBuffer: the decoded channels (4 bytes a sample, 55 MB for
    // 5 minutes at 48 kHz) are released now rather than whenever this thread next collects.
    for (const ch of a.channels) release(ch.buffer as ArrayBuffer);
    setState({ audio: buf });
    setState({ audioStart: a.start });
  } catch (e) {
    if (!(e instanceof CancelledError)) say('warning', `The audio could not be decoded for playback: ${errText(e)}`);
  }
}

export function clearVideo(): void {
  resetDetect('frame');
  player.pause();
  jobs.media?.terminate();
  jobs.media = null;
  setState({ video: null });
  setState({ refPoints: null, keys: [] });
  setState({ tracks: null });
  showTracksInPreview();
  setState({ refIndex: 0 });
  setState({ current: 0 });
  setState({ audio: null });
  editors.frame.setPoints(null, false);
  editors.frame.setImage(null, 0, 0);
  editors.frame.clearHistory();
  for (const id of ['video-name', 'frame-dims', 'frame-problems']) $(id).textContent = '';
  $('frame-stage').classList.remove('has-image');
  timeline.frameCount = 0;
  timeline.series = null;
  delete (window as unknown as { talkfaceDebug?: object }).talkfaceDebug;
}
