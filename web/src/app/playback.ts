/** The page's player (ui/player.ts) and timeline (ui/timeline.ts), wired to the store and the shown frame. */
import { seek, showFrame, updateFrameUi } from '../media/frames';
import { Player } from '../ui/player';
import { Timeline } from '../ui/timeline';
import { nextDoubtful } from '../points/confidence';
import { $ } from './dom';
import { moveKeyTo } from './keys';
import { say } from './messages';
import { jobs, setState, state } from './store';

function setPlayLabel(playing: boolean): void {
  const b = $('play-button');
  b.innerHTML = playing
    ? '<svg class="ic" viewBox="0 0 16 16" aria-hidden="true"><path d="M3.5 2.5h3v11h-3zM9.5 2.5h3v11h-3z"/></svg><span>Pause</span>'
    : '<svg class="ic" viewBox="0 0 16 16" aria-hidden="true"><path d="M4 2.5v11l9-5.5z"/></svg><span>Play</span>';
  b.setAttribute('aria-pressed', String(playing));
}

export const player = new Player({
  video: () => state.video?.info ?? null,
  media: () => jobs.media,
  audio: () => (state.audio ? { buffer: state.audio, start: state.audioStart } : null),
  current: () => state.current,
  show: (f) => {
    setState({ current: f.index });
    showFrame(f);
    updateFrameUi();
  },
  loop: () => $<HTMLInputElement>('loop-toggle').checked,
  paused: () => void seek(state.current, true),
  label: setPlayLabel,
});

export const timeline = new Timeline($<HTMLCanvasElement>('chart'), {
  seek: (f) => {
    if (player.playing) player.pause();
    void seek(f);
  },
  moveKey: (from, to) => moveKeyTo(from, to),
});

/** Jumps to the next doubtful frame (`dir` 1) or the previous one (−1); says so when there is none. */
export function jumpDoubtful(dir: 1 | -1): void {
  const conf = state.tracks?.confidence;
  if (!state.video || !state.tracks) return;
  if (!conf) return say('info', 'These tracks carry no confidence per frame, so no frame is marked doubtful.');
  const i = nextDoubtful(conf, state.current, dir);
  if (i < 0) return say('info', 'No frame is doubtful: every frame is tracked with confidence.');
  if (player.playing) player.pause();
  void seek(i);
}

/** One frame back or forward (pauses playback). */
export function step(d: number): void {
  if (!state.video) return;
  if (player.playing) player.pause();
  void seek(state.current + d);
}
