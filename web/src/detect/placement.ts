/**
 * Automatic first placement on the photo or on the video model's reference
 * frame: Face Mesh (autoplace.ts, in the points worker), then the engine's
 * symmetry adjustment (§4.2.2); its state on the Detect button (`data-detect`)
 * and in a chip on the image; its result in #message.
 */
import { $, errText } from '../app/dom';
import { editors } from '../app/editors';
import { clearMessage, messageEl, say } from '../app/messages';
import { player } from '../app/playback';
import { jobs, state } from '../app/store';
import { update } from '../app/view';
import { seek } from '../media/frames';
import { CancelledError } from '../workers/rpc';
import { pointsBridge } from '../workers/spawn';
import { type Placement, placePoints } from './autoplace';

export type Which = 'photo' | 'frame';
export type Level = 'error' | 'warning' | 'info';
export type DetectState = 'running' | 'placed' | 'none' | 'unavailable' | 'kept';

export interface DetectRun {
  /** The last run asked for (runs queue: one image at a time). */
  running: Promise<void> | null;
  /** Bumped by every run asked for and by every new image: only the newest run shows its state. */
  gen: number;
  /** Bumped by every change of the points made by the user (file, box, drag, undo…). */
  version: number;
}
export const photoDetect: DetectRun = { running: null, gen: 0, version: 0 };
export const frameDetect: DetectRun = { running: null, gen: 0, version: 0 };
export const detectRun = (which: Which): DetectRun => (which === 'photo' ? photoDetect : frameDetect);

/** The user changed the points (file, box, drag, undo…): a placement still running keeps its hands off. */
export function userChanged(which: Which): void {
  detectRun(which).version++;
}

/**
 * The automatic placement's state, for people (a chip on the image) and
 * scripts (`data-detect` on the Detect button): `running`, then `placed`,
 * `none` (no face found), `unavailable` (no detector here) or `kept` (the
 * user placed points meanwhile, or the image changed: nothing was changed).
 * No attribute: nothing was tried on this image. A chip stays up after
 * `none` / `unavailable` until points are placed.
 */
export function setDetect(which: Which, st: DetectState | null, chip = ''): void {
  const button = $<HTMLButtonElement>(`${which}-detect-button`);
  const el = $(`${which}-detect-status`);
  if (st) button.dataset.detect = st;
  else delete button.dataset.detect;
  button.setAttribute('aria-busy', String(st === 'running'));
  el.dataset.state = st ?? '';
  el.textContent = st === 'running' ? 'Finding the face…' : chip;
  el.hidden = !el.textContent;
  $(`${which}-box-button`).classList.toggle('suggest', !!chip && (st === 'none' || st === 'unavailable'));
  update();
}

export function hideDetectChip(which: Which): void {
  const el = $(`${which}-detect-status`);
  if (el.dataset.state !== 'running') el.hidden = true;
  $(`${which}-box-button`).classList.remove('suggest');
}

/** A new image (or none): forget the last placement's state; a run still going ends unseen. */
export function resetDetect(which: Which): void {
  detectRun(which).gen++;
  pendingNote[which] = null;
  setDetect(which, null);
}

/** A load's message that waits for its placement: replaced by load + result while it is still shown. */
export const pendingNote: Record<Which, { text: string; level: Level; prefix: string } | null> = {
  photo: null,
  frame: null,
};
export const LEVELS: Level[] = ['info', 'warning', 'error'];
export const maxLevel = (a: Level, b: Level): Level => (LEVELS.indexOf(a) >= LEVELS.indexOf(b) ? a : b);

/** Says `prefix + " Finding the face…"` and remembers it for `sayPlaced`. */
export function sayFinding(which: Which, level: Level, prefix: string): void {
  const text = `${prefix} Finding the face${which === 'frame' ? ' on the reference frame' : ''}…`.trim();
  pendingNote[which] = { text, level, prefix };
  say(level, text);
}

/** Takes back a "Finding the face…" still shown: the load's message alone stays (or none). */
export function dropNote(which: Which): void {
  const note = pendingNote[which];
  pendingNote[which] = null;
  if (!note || messageEl.textContent !== note.text) return;
  if (note.prefix) say(note.level, note.prefix);
  else clearMessage();
}

/** The placement's result in #message, without hiding a newer, more important message. */
export function sayPlaced(which: Which, level: Level, result: string): void {
  const note = pendingNote[which];
  pendingNote[which] = null;
  const cur = messageEl.textContent ?? '';
  const curLevel = (messageEl.dataset.level as Level) || 'info';
  if (note && cur === note.text) say(maxLevel(note.level, level), `${note.prefix} ${result}`.trim());
  else if (!cur || curLevel === 'info') say(level, result);
  else if (curLevel === 'warning') say(maxLevel(curLevel, level), `${cur} ${result}`);
  // After an error, the error stays; the chip on the image tells the result.
}

/** Lets the page paint (the new image, the chip) before the image is read for the detector. */
export function nextPaint(): Promise<void> {
  return new Promise((r) => {
    const t = setTimeout(r, 100);
    requestAnimationFrame(() => {
      clearTimeout(t);
      setTimeout(r, 0);
    });
  });
}

/** The score (see detect/mapping.ts `plausibility`) under which the points come with a warning. */
export const DOUBTFUL_SCORE = 0.5;
/**
 * Frontality (`ImageDetection.frontality`) under which found points are not symmetrized:
 * the mirror adjustment of §4.2.2 assumes a frontal face, and on a turned one
 * (the Mona Lisa, 0.75) it moves points off the lips by several pixels
 * (measured: 1.9 px mean error against the reference as found, 3.7 px
 * symmetrized; the frontal woman-frontal.jpg: 2.1 px either way).
 */
export const SYMMETRIC_FRONTALITY = 0.8;

/**
 * Automatic first placement on the photo or on the video
 * model's reference frame: Face Mesh in the points worker, then the engine's
 * symmetry adjustment (§4.2.2) when the panel's Symmetry toggle is on. One
 * undoable step. Nothing changes when the user places points meanwhile (a
 * file, a box, a drag), or when the image or reference frame changes.
 * `explicit`: the Detect button (replaces existing points); otherwise a load,
 * which does nothing where points are already placed.
 */
export function autoPlace(which: Which, explicit: boolean): Promise<void> {
  const run = detectRun(which);
  const gen = ++run.gen;
  const show = (st: DetectState, chip = '') => {
    if (run.gen === gen) setDetect(which, st, chip);
  };
  show('running');
  const p: Promise<void> = (run.running ?? Promise.resolve())
    .then(() => placeOn(which, explicit, show, () => run.gen !== gen))
    .catch((e) => {
      show('unavailable', 'Automatic placement failed: use ▭ Box');
      console.error(e);
    })
    .finally(() => {
      if (run.running === p) run.running = null;
      // Nothing placed (the user did, or the image changed): "Finding the face…" must not stay up.
      if (run.gen === gen) dropNote(which);
      update();
    });
  run.running = p;
  update();
  return p;
}

export async function placeOn(
  which: Which,
  explicit: boolean,
  show: (st: DetectState, chip?: string) => void,
  superseded: () => boolean,
): Promise<void> {
  const isPhoto = which === 'photo';
  const ed = isPhoto ? editors.photo : editors.frame;
  const photo = state.photo;
  const video = state.video;
  const bridge = jobs.media;
  const ref = state.refIndex;
  if ((isPhoto ? !photo : !video || !bridge) || (!explicit && (isPhoto ? editors.photo.points : state.refPoints))) {
    return show('kept');
  }
  const version = () => detectRun(which).version;
  const v0 = version();
  const stale = () =>
    superseded() ||
    version() !== v0 ||
    (isPhoto
      ? state.photo !== photo
      : state.video !== video || state.refIndex !== ref || jobs.media !== bridge || state.busy === 'track');
  let source: ImageBitmap | null = null;
  let out: Placement;
  try {
    await nextPaint();
    if (stale()) return show('kept');
    source = isPhoto ? await createImageBitmap(photo!.bitmap) : (await bridge!.call('still', { index: ref })).bitmap;
    out = await placePoints(source, () => !stale());
  } catch (e) {
    if (stale() || e instanceof CancelledError) return show('kept');
    out = {
      kind: 'unavailable',
      reason: `the ${isPhoto ? 'photo' : 'reference frame'} could not be read (${errText(e)})`,
    };
  } finally {
    source?.close();
  }
  if (out.kind === 'found') {
    let pts = out.points;
    const symmetry = $<HTMLInputElement>(`${which}-snap`).checked;
    const turned = out.frontality < SYMMETRIC_FRONTALITY;
    if (symmetry && !turned) {
      try {
        pts = await pointsBridge.call('symmetrize', { xy: pts });
      } catch {
        /* keep them as found */
      }
    }
    if (!isPhoto && !stale() && state.current !== state.refIndex) {
      // The user scrubbed away meanwhile: the points go on the reference frame, shown again.
      player.pause();
      await seek(state.refIndex, true);
    }
    if (stale()) return show('kept');
    ed.setPoints(pts);
    show('placed');
    const where = isPhoto ? 'on the face' : 'on the reference frame';
    const next = isPhoto ? '' : ', then track';
    const asFound = symmetry && turned ? ' (the face is turned, so they were left as found, not symmetrized)' : '';
    if (out.score < DOUBTFUL_SCORE) {
      sayPlaced(
        which,
        'warning',
        `26 points placed ${where} automatically${asFound}, but the face looks turned or partly cut off: check them carefully (drag to adjust, or ▭ Box)${next}.`,
      );
    } else {
      sayPlaced(
        which,
        'info',
        `26 points placed ${where} automatically${asFound}: check them and drag any that are off (Ctrl+Z undoes)${next}.`,
      );
    }
    return;
  }
  if (out.kind === 'stale' || stale()) return show('kept');
  const place = isPhoto ? 'in the photo' : 'on the reference frame';
  const box = isPhoto ? '▭ Box' : '▭ Box on the video model';
  if (out.kind === 'none') {
    show('none', 'No face found: use ▭ Box');
    sayPlaced(which, 'warning', `No face found ${place}: draw a box around the lips (${box}), then adjust the points.`);
  } else {
    show('unavailable', 'Automatic placement unavailable: use ▭ Box');
    const reason = out.reason.replace(/:\s*place the points by hand\.?$/i, '');
    sayPlaced(
      which,
      'warning',
      `Automatic placement is not available (${reason}): draw a box around the lips (${box}), then adjust the points.`,
    );
  }
}
