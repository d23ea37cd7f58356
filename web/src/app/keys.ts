/**
 * Key frames on the page: points dragged on any tracked frame make it a key
 * (the reference frame is the first key), keys move on the timeline and are
 * deleted; each change is one undoable step of the frame editor's history, and
 * after it only the frames between the neighbouring keys track again.
 */
import { hideDetectChip, userChanged } from '../detect/placement';
import { applyFramePoints, invalidateTracks, pushComposer } from '../media/frames';
import { changedFrames, keyAt, moveKey, removeKey, retrackRange, setKey, type Key } from '../points/keyframes';
import { checkProblems } from '../points/points-files';
import { track } from '../points/tracking';
import type { EditorHistory } from '../ui/editor';
import { say } from './messages';
import { timeline } from './playback';
import { allKeys, setState, state } from './store';

/** What the history restores: the reference frame's points and the other keys (both immutable). */
interface Snapshot {
  refPoints: Float32Array | null;
  keys: readonly Key[];
}

const past: Snapshot[] = [];
const future: Snapshot[] = [];
const snapshot = (): Snapshot => ({ refPoints: state.refPoints, keys: state.keys });
const LIMIT = 200;

function busyNow(): boolean {
  if (state.busy !== 'track') return false;
  say('warning', 'Wait for the tracking to finish (or cancel it) before changing the key frames.');
  return true;
}

function restore(s: Snapshot, onto: Snapshot[], what: string): void {
  const before = snapshot();
  onto.push(before);
  setState({ refPoints: s.refPoints, keys: s.keys });
  applyFramePoints(state.current);
  keysChanged(before, what);
}

/** The frame editor's undo history: key frames and the reference frame's points. */
export const frameHistory: EditorHistory = {
  record() {
    past.push(snapshot());
    if (past.length > LIMIT) past.shift();
    future.length = 0;
  },
  undo() {
    if (busyNow()) return false;
    const s = past.pop();
    if (!s) return false;
    restore(s, future, 'Undone');
    return true;
  },
  redo() {
    if (busyNow()) return false;
    const s = future.pop();
    if (!s) return false;
    restore(s, past, 'Redone');
    return true;
  },
  clear() {
    past.length = 0;
    future.length = 0;
  },
};

/** Every key with `s`'s points (the reference frame's included). */
function keysOf(s: Snapshot): Key[] {
  const keys = s.keys.filter((k) => k.index !== state.refIndex);
  return s.refPoints ? setKey(keys, state.refIndex, s.refPoints) : keys;
}

/** After a change of the keys from `before` to now: the checks, the preview, and the frames around the change track again. */
function keysChanged(before: Snapshot, what: string): void {
  userChanged('frame');
  void checkProblems('frame');
  pushComposer();
  timeline.keys = allKeys().map((k) => k.index);
  timeline.render();
  if (!state.tracks || !state.video) {
    if (before.refPoints !== state.refPoints) invalidateTracks();
    return;
  }
  const frames = changedFrames(keysOf(before), allKeys());
  const range = retrackRange(allKeys(), frames, state.video.info.frameCount);
  if (!range || !state.refPoints) {
    if (!state.refPoints) invalidateTracks();
    return;
  }
  void track(undefined, { range, what });
}

/** The frame editor's points changed by the user (drag, box, points file, undo…) on the frame shown. */
export function framePointsChanged(p: Float32Array | null): void {
  const i = state.current;
  const before = snapshot();
  if (i === state.refIndex) {
    if (p) hideDetectChip('frame');
    setState({ refPoints: p ? p.slice() : null });
  } else if (state.tracks && p) {
    setState({ keys: setKey(state.keys, i, p) });
  } else return;
  keysChanged(before, i === state.refIndex ? `Reference frame ${i + 1} changed` : `Key frame ${i + 1} set`);
}

/** Whether the frame editor may change the shown frame's points: the reference frame, or any frame once tracked. */
export function frameEditable(): boolean {
  return state.busy !== 'track' && (state.current === state.refIndex || !!state.tracks);
}

/** Moves the key at `from` (not the reference frame) to `to`, its points with it. */
export function moveKeyTo(from: number, to: number): void {
  if (busyNow() || from === to || !keyAt(state.keys, from)) return;
  if (to === state.refIndex)
    return say('warning', `Frame ${to + 1} is the reference frame: a key cannot be moved onto it.`);
  frameHistory.record();
  const before = snapshot();
  setState({ keys: moveKey(state.keys, from, to) });
  applyFramePoints(state.current);
  keysChanged(before, `Key frame ${from + 1} moved to frame ${to + 1}`);
}

/** Deletes the key on the frame shown (the reference frame stays: it is the first key). */
export function deleteShownKey(): void {
  const i = state.current;
  if (i === state.refIndex && state.tracks)
    return say(
      'warning',
      `Frame ${i + 1} is the reference frame, the first key: make another frame the reference first.`,
    );
  if (!keyAt(state.keys, i) || busyNow()) return;
  frameHistory.record();
  const before = snapshot();
  setState({ keys: removeKey(state.keys, i) });
  applyFramePoints(i);
  keysChanged(before, `Key frame ${i + 1} deleted`);
}

/** Whether the frame shown is a key other than the reference frame (what Delete acts on). */
export function shownIsKey(): boolean {
  return !!keyAt(state.keys, state.current);
}
