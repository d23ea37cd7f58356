/** The page's inputs: file inputs, drops and pastes routed to the photo, the video model or a points file; buttons; keyboard. */
import { warmDetector } from '../detect/autoplace';
import { autoPlace, resetDetect, sayFinding } from '../detect/placement';
import { exportVideo } from '../export/run';
import { applyFramePoints, drawResult, invalidateTracks, pushComposer, seek } from '../media/frames';
import { loadPhotoFile } from '../media/photo';
import { loadVideoFile } from '../media/video';
import { checkProblems, loadPointsFile } from '../points/points-files';
import { track } from '../points/tracking';
import { keyAt, removeKey } from '../points/keyframes';
import { loadTracksFile, looksLikeTracks, tracksJson } from '../points/tracks-json';
import { openRecorder } from '../ui/recorder';
import { $ } from './dom';
import { editors } from './editors';
import { afterExample, exampleBusy, leaveExample, startOwn, userInput } from './example';
import { say } from './messages';
import { deleteShownKey, shownIsKey } from './keys';
import { jumpDoubtful, player, step } from './playback';
import { cancelRunning, setState, state } from './store';

type Hint = 'photo' | 'video' | 'photo-points' | 'frame-points' | 'tracks';

/** A JSON file: a tracks file (by its content, or its input) or a points file for the photo or the reference frame. */
async function routeJson(file: File, hint?: Hint): Promise<void> {
  if (hint === 'tracks' || (hint !== 'photo-points' && looksLikeTracks(await file.text(), file.name))) {
    await loadTracksFile(file);
    return;
  }
  await loadPointsFile(
    hint === 'frame-points' || hint === 'video'
      ? 'frame'
      : hint === 'photo' || hint === 'photo-points'
        ? 'photo'
        : state.photo && !editors.photo.points
          ? 'photo'
          : 'frame',
    file,
  );
}

export function routeFile(file: File, hint?: Hint): void {
  if (!state.model || exampleBusy()) {
    afterExample(() => routeFile(file, hint));
    return;
  }
  userInput();
  const isJson = /\.json$/i.test(file.name) || file.type === 'application/json';
  if (isJson || hint === 'tracks') {
    void routeJson(file, hint);
    return;
  }
  const looksVideo = file.type.startsWith('video/') || /\.(mp4|m4v|webm|mkv|mov)$/i.test(file.name);
  const looksImage = file.type.startsWith('image/') || /\.(jpe?g|png|webp|gif|bmp|avif)$/i.test(file.name);
  if (hint === 'photo' || (!hint && looksImage)) void loadPhotoFile(file, file.name).then((ok) => ok && leaveExample());
  else if (hint === 'video' || (!hint && looksVideo))
    void loadVideoFile(file, file.name).then((ok) => ok && leaveExample());
  else say('error', `“${file.name}” is neither a photo (JPEG, PNG, WebP) nor a video model (MP4, WebM).`);
}

export function wireInputs(): void {
  const fileInput = (id: string, kind: Hint) => {
    const el = $<HTMLInputElement>(id);
    el.addEventListener('change', () => {
      const f = el.files?.[0];
      el.value = '';
      if (f) routeFile(f, kind);
    });
  };
  // The detector (about 3 MB, once, in the points worker) loads and warms up at once, off the main thread.
  warmDetector();
  for (const id of ['photo-input', 'video-input']) $(id).addEventListener('click', warmDetector, { once: true });
  window.addEventListener('dragenter', warmDetector, { once: true });
  fileInput('photo-input', 'photo');
  fileInput('video-input', 'video');
  fileInput('photo-points-input', 'photo-points');
  fileInput('video-points-input', 'frame-points');
  fileInput('tracks-input', 'tracks');

  const zones: [HTMLElement, 'photo' | 'video'][] = [
    [$('photo-drop'), 'photo'],
    [$('photo-panel'), 'photo'],
    [$('video-drop'), 'video'],
    [$('frame-panel'), 'video'],
  ];
  for (const [el, kind] of zones) {
    el.addEventListener('dragover', (e) => {
      e.preventDefault();
      el.classList.add('over');
    });
    el.addEventListener('dragleave', () => el.classList.remove('over'));
    el.addEventListener('drop', (e) => {
      e.preventDefault();
      e.stopPropagation();
      el.classList.remove('over');
      const f = e.dataTransfer?.files[0];
      if (f) routeFile(f, kind);
    });
  }
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    const f = e.dataTransfer?.files[0];
    if (f) routeFile(f);
  });
  window.addEventListener('paste', (e) => {
    const item = Array.from(e.clipboardData?.items ?? []).find((it) => it.kind === 'file');
    const f = item?.getAsFile();
    if (f) {
      e.preventDefault();
      const named =
        f.name && f.name !== 'image.png' ? f.name : `pasted.${(f.type.split('/')[1] || 'png').replace('jpeg', 'jpg')}`;
      routeFile(new File([f], named, { type: f.type }), f.type.startsWith('image/') ? 'photo' : undefined);
    }
  });

  $('track-button').addEventListener('click', () => void track());
  $('export-button').addEventListener('click', () => void exportVideo());
  $('tracks-button').addEventListener('click', tracksJson);
  $('delete-key-button').addEventListener('click', deleteShownKey);
  $('cancel-button').addEventListener('click', cancelRunning);
  $('play-button').addEventListener('click', () => player.toggle());
  $('prev-button').addEventListener('click', () => step(-1));
  $('next-button').addEventListener('click', () => step(1));
  $<HTMLInputElement>('frame-slider').addEventListener('input', (e) => {
    if (player.playing) player.pause();
    void seek(Number((e.target as HTMLInputElement).value));
  });
  $('set-ref-button').addEventListener('click', () => {
    if (!state.video || state.busy) return;
    const i = state.current;
    // Tracked points are this frame's own; without tracks the points come from the old reference
    // frame, so the face is searched on this one (kept when none is found).
    const own = !!state.tracks;
    // A key on that frame becomes the reference frame's points; the other keys stay.
    const key = keyAt(state.keys, i);
    if (key) setState({ refPoints: key.points });
    else if (state.tracks) setState({ refPoints: state.tracks.points.slice(i * 52, i * 52 + 52) });
    setState({ refIndex: i, keys: removeKey(state.keys, i) });
    editors.frame.clearHistory();
    resetDetect('frame');
    invalidateTracks();
    applyFramePoints(i);
    pushComposer();
    void checkProblems('frame');
    const order = '(frames after it are tracked forward, before it backward)';
    if (own) {
      say('info', `Frame ${i + 1} is now the reference frame: check its points, then track again ${order}.`);
    } else {
      sayFinding('frame', 'info', `Frame ${i + 1} is now the reference frame ${order}.`);
      void autoPlace('frame', true);
    }
  });
  for (const id of ['edge-input', 'hedge-input']) $(id).addEventListener('change', pushComposer);
  $('mode-select').addEventListener('change', invalidateTracks);
  $('edge-input').addEventListener('change', invalidateTracks);
  $('own-files-button').addEventListener('click', () => afterExample(startOwn));
  $('record-button').addEventListener('click', async () => {
    await new Promise<void>((r) => afterExample(r));
    player.pause();
    openRecorder(
      (blob, name) => void loadVideoFile(blob, name).then((ok) => ok && leaveExample()),
      (m) => say('error', m),
    );
  });

  window.addEventListener('keydown', (e) => {
    const t = e.target as HTMLElement;
    if (
      t &&
      ((t.tagName === 'INPUT' &&
        (t as HTMLInputElement).type !== 'range' &&
        (t as HTMLInputElement).type !== 'checkbox') ||
        t.tagName === 'SELECT' ||
        t.tagName === 'TEXTAREA')
    )
      return;
    if (!state.model) return;
    if ((e.ctrlKey || e.metaKey) && (e.key === 'z' || e.key === 'Z' || e.key === 'y')) {
      const ed = editors.active ?? editors.photo;
      if (!ed) return;
      e.preventDefault();
      if (e.key === 'y' || e.shiftKey) ed.redo();
      else ed.undo();
      return;
    }
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.key === ' ') {
      e.preventDefault();
      if (!e.repeat) player.toggle();
    } else if (e.key === 'ArrowLeft') {
      e.preventDefault();
      step(-1);
    } else if (e.key === 'ArrowRight') {
      e.preventDefault();
      step(1);
    } else if (e.key === 'n' || e.key === 'N') {
      e.preventDefault();
      jumpDoubtful(e.shiftKey ? -1 : 1);
    } else if (e.key === 'Delete' || e.key === 'Backspace') {
      if (!shownIsKey() && state.current !== state.refIndex) return;
      e.preventDefault();
      deleteShownKey();
    } else if (e.key === 'Escape') {
      // Escape cancels a running job as the Cancel button does, else it leaves the box mode.
      if (!$('cancel-button').hidden) {
        cancelRunning();
        return;
      }
      editors.photo?.inBoxMode && editors.photo.startBox();
      editors.frame?.inBoxMode && editors.frame.startBox();
    }
  });
  // Space on a focused button would also "click" it on keyup: the page's shortcut wins.
  window.addEventListener('keyup', (e) => {
    if (e.key === ' ' && (e.target as HTMLElement)?.tagName === 'BUTTON') e.preventDefault();
  });
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = window.setTimeout(() => (state.video ? void seek(state.current, true) : drawResult(null)), 120);
  });
}
