/**
 * The photo's and the reference frame's points editors (ui/editor.ts) and the
 * buttons of their toolbars.
 */
import { autoPlace, hideDetectChip, sayFinding, userChanged } from '../detect/placement';
import { pushComposer } from '../media/frames';
import { checkProblems, savePoints } from '../points/points-files';
import { PointsEditor } from '../ui/editor';
import type { PointModelInfo } from '../workers/points-protocol';
import { pointsBridge } from '../workers/spawn';
import { $ } from './dom';
import { say } from './messages';
import { frameEditable, frameHistory, framePointsChanged } from './keys';

export const photoCanvas = $<HTMLCanvasElement>('photo-canvas');
export const frameCanvas = $<HTMLCanvasElement>('frame-canvas');
export const resultCanvas = $<HTMLCanvasElement>('result-canvas');
export interface Editors {
  photo: PointsEditor;
  frame: PointsEditor;
  /** The editor last used: the keyboard's undo / redo go to it. */
  active: PointsEditor | null;
}

/** The two editors, made once the point model is known (`makeEditors`). */
export const editors = { active: null } as Editors;

export function makeEditors(model: PointModelInfo): void {
  editors.photo = new PointsEditor(photoCanvas, model, {
    fitBox: (x0, y0, x1, y1) => pointsBridge.call('fit', { x0, y0, x1, y1 }),
    changed: (p) => {
      userChanged('photo');
      if (p) hideDetectChip('photo');
      void checkProblems('photo');
      pushComposer();
    },
    focus: () => (editors.active = editors.photo),
  });
  editors.frame = new PointsEditor(frameCanvas, model, {
    fitBox: (x0, y0, x1, y1) => pointsBridge.call('fit', { x0, y0, x1, y1 }),
    changed: framePointsChanged,
    focus: () => (editors.active = editors.frame),
    history: frameHistory,
  });
  const boxButtons: [PointsEditor, string][] = [
    [editors.photo, 'photo-box-button'],
    [editors.frame, 'frame-box-button'],
  ];
  for (const [ed, id] of boxButtons) {
    const b = $<HTMLButtonElement>(id);
    b.setAttribute('aria-pressed', 'false');
    ed.onModeChange = (m) => b.setAttribute('aria-pressed', String(m === 'box'));
    b.addEventListener('click', () => {
      editors.active = ed;
      ed.startBox();
    });
  }
  for (const [ed, pre] of [
    [editors.photo, 'photo'],
    [editors.frame, 'frame'],
  ] as const) {
    $(`${pre}-undo`).addEventListener('click', () => ed.undo());
    $(`${pre}-redo`).addEventListener('click', () => ed.redo());
    $(`${pre}-zoom-in`).addEventListener('click', () => ed.zoomBy(1.5));
    $(`${pre}-zoom-out`).addEventListener('click', () => ed.zoomBy(1 / 1.5));
    $(`${pre}-zoom-fit`).addEventListener('click', () => ed.fit());
    const snap = $<HTMLInputElement>(`${pre}-snap`);
    snap.addEventListener('change', () => (ed.snap = snap.checked));
    $(`${pre}-sym-button`).addEventListener('click', async () => {
      if (!ed.points)
        return say('warning', 'Place the points first (draw a box around the lips or load a points file).');
      if (ed === editors.frame && !frameEditable()) return;
      ed.setPoints(await pointsBridge.call('symmetrize', { xy: ed.points }));
    });
  }
  $('photo-save').addEventListener('click', () => savePoints('photo'));
  $('frame-save').addEventListener('click', () => savePoints('frame'));
  $('photo-detect-button').addEventListener('click', () => {
    editors.active = editors.photo;
    sayFinding('photo', 'info', '');
    void autoPlace('photo', true);
  });
  $('frame-detect-button').addEventListener('click', () => {
    editors.active = editors.frame;
    sayFinding('frame', 'info', '');
    void autoPlace('frame', true);
  });
}
