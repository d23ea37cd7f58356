/** Brings the page in line with the store: `body[data-state]`, the example banner, which buttons are enabled. */
import { frameDetect, photoDetect } from '../detect/placement';
import { updateFrameUi } from '../media/frames';
import { $ } from './dom';
import { editors } from './editors';
import { frameEditable } from './keys';
import { state } from './store';

export function update(): void {
  const has = !!(state.photo && state.video);
  document.body.dataset.state =
    state.busy === 'track'
      ? 'tracking'
      : state.busy === 'export'
        ? 'exporting'
        : state.video && state.tracks
          ? 'tracked'
          : has
            ? 'ready'
            : 'empty';
  document.body.classList.toggle('example', state.example);
  $('example-banner').hidden = !state.example;
  const busy = !!state.busy;
  $<HTMLButtonElement>('track-button').disabled = busy || !state.video;
  $<HTMLButtonElement>('export-button').disabled = busy || !state.tracks || !state.photo;
  $<HTMLButtonElement>('tracks-button').disabled = !state.tracks;
  $<HTMLButtonElement>('play-button').disabled = !state.video || state.busy === 'export';
  $<HTMLButtonElement>('prev-button').disabled = !state.video;
  $<HTMLButtonElement>('next-button').disabled = !state.video;
  $<HTMLButtonElement>('record-button').disabled = busy;
  for (const id of ['photo-box-button', 'photo-sym-button', 'photo-save', 'photo-undo', 'photo-redo'])
    $<HTMLButtonElement>(id).disabled = !state.photo;
  $<HTMLButtonElement>('photo-detect-button').disabled =
    !state.photo || !!photoDetect.running || state.busy === 'export';
  $<HTMLButtonElement>('frame-detect-button').disabled = !state.video || !!frameDetect.running || !!state.busy;
  for (const id of ['frame-box-button', 'frame-sym-button', 'frame-save', 'frame-undo', 'frame-redo']) {
    $<HTMLButtonElement>(id).disabled = !state.video || state.busy === 'track';
  }
  if (editors.frame) editors.frame.setEditable(frameEditable());
  updateFrameUi();
}
