/**
 * Key frames: frames whose 26 points the user set (the reference frame is the
 * first key). Pure functions over immutable lists, sorted by frame: add,
 * move, delete, what changed between two lists, which frames re-track after a
 * change (from the key before it to the key after it), and how a re-track's
 * output merges into the tracks the page holds.
 */
import type { TrackOutput } from '../workers/job-protocol';

/** A key frame: its index and its 26 points (52 numbers, image pixels). */
export interface Key {
  readonly index: number;
  readonly points: Float32Array;
}

/** The tracker's report on its own run: absent from tracks loaded from a file. */
type RunReport = 'confidence' | 'found' | 'reacquired' | 'range' | 'detectorProblem' | 'stages';

/**
 * Tracks as the page holds them: the tracker's output, with a confidence (0–1) and
 * whether the face was found, per frame, when the tracker (or the file) gives them.
 */
export type Tracks = Omit<TrackOutput, RunReport> & Partial<Pick<TrackOutput, RunReport>>;

/** `keys` with frame `index` set to `points` (added or replaced), sorted. */
export function setKey(keys: readonly Key[], index: number, points: Float32Array): Key[] {
  const out = keys.filter((k) => k.index !== index);
  out.push({ index, points: points.slice() });
  return out.sort((a, b) => a.index - b.index);
}

/** `keys` without frame `index`. */
export function removeKey(keys: readonly Key[], index: number): Key[] {
  return keys.filter((k) => k.index !== index);
}

/** `keys` with the key at `from` moved to `to`, its points with it (a key already at `to` is replaced). */
export function moveKey(keys: readonly Key[], from: number, to: number): Key[] {
  const k = keys.find((x) => x.index === from);
  if (!k || from === to) return keys.slice();
  return setKey(removeKey(keys, from), to, k.points);
}

export function keyAt(keys: readonly Key[], index: number): Key | undefined {
  return keys.find((k) => k.index === index);
}

function samePoints(a: Float32Array | null | undefined, b: Float32Array | null | undefined): boolean {
  if (!a || !b) return a === b;
  if (a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

/** Frames whose key was added, removed or changed from `before` to `after`, ascending. */
export function changedFrames(before: readonly Key[], after: readonly Key[]): number[] {
  const frames = new Set<number>();
  for (const k of before) if (!samePoints(k.points, keyAt(after, k.index)?.points)) frames.add(k.index);
  for (const k of after) if (!samePoints(k.points, keyAt(before, k.index)?.points)) frames.add(k.index);
  return [...frames].sort((a, b) => a - b);
}

/**
 * The frames `[a, b)` that re-track after the keys at `frames` changed: from the
 * last key before the first of them (frame 0 when none) to the first key after
 * the last of them (the clip's end `n` when none), among the keys `keys` now.
 * A key at a changed frame itself is inside the range. Null when nothing changed.
 */
export function retrackRange(keys: readonly Key[], frames: readonly number[], n: number): [number, number] | null {
  if (!frames.length || n <= 0) return null;
  const lo = Math.min(...frames);
  const hi = Math.max(...frames);
  let a = 0;
  let b = n;
  for (const k of keys) {
    if (k.index < lo) a = Math.max(a, k.index);
    if (k.index > hi) b = Math.min(b, k.index);
  }
  return [Math.max(0, Math.min(a, n)), Math.max(0, Math.min(b, n))];
}

function frameFinite(points: Float32Array, i: number): boolean {
  for (let k = i * 52; k < i * 52 + 52; k++) if (!Number.isFinite(points[k])) return false;
  return true;
}

/**
 * `old` with frames `[a, b)` taken from `fresh` (a tracker's output for the same
 * clip: frames outside the range may be NaN, and a frame inside it whose points
 * are not all finite keeps the old one; without a confidence from `fresh` those
 * frames' confidence becomes unknown, NaN), then every key's points written on its
 * frame, where the key is also fully confident. Without `old` every frame comes
 * from `fresh`. Returns new arrays; neither input changes.
 */
export function mergeTracks(old: Tracks | null, fresh: Tracks, range: [number, number], keys: readonly Key[]): Tracks {
  const n = fresh.states.length;
  const base = old ?? fresh;
  const a = old ? Math.max(0, range[0]) : 0;
  const b = old ? Math.min(n, range[1]) : n;
  const out: Tracks = {
    ...base,
    points: base.points.slice(),
    head: base.head.slice(),
    states: base.states.slice(),
    closed: base.closed.slice(),
    changed: base.changed.slice(),
    mw0: base.mw0.slice(),
    mh0: base.mh0.slice(),
    mode: fresh.mode,
  };
  const conf = base.confidence?.slice() ?? (fresh.confidence ? new Float32Array(n).fill(NaN) : undefined);
  if (conf) out.confidence = conf;
  if (base.found || fresh.found) out.found = base.found?.slice() ?? new Uint8Array(n);
  if (old) {
    for (let i = a; i < b; i++) {
      if (!frameFinite(fresh.points, i)) continue;
      out.points.set(fresh.points.subarray(i * 52, i * 52 + 52), i * 52);
      out.head.set(fresh.head.subarray(i * 4, i * 4 + 4), i * 4);
      out.states[i] = fresh.states[i];
      out.closed[i] = fresh.closed[i];
      out.changed[i] = fresh.changed[i];
      out.mw0[i] = fresh.mw0[i];
      out.mh0[i] = fresh.mh0[i];
      if (conf) conf[i] = fresh.confidence ? fresh.confidence[i] : NaN;
      if (out.found && fresh.found) out.found[i] = fresh.found[i];
    }
  }
  return withKeys(out, keys);
}

/** `t` (changed in place) with every key's points on its frame, and a confidence of 1 there. */
export function withKeys(t: Tracks, keys: readonly Key[]): Tracks {
  const n = t.states.length;
  for (const k of keys) {
    if (k.index < 0 || k.index >= n || k.points.length !== 52) continue;
    t.points.set(k.points, k.index * 52);
    if (t.confidence) t.confidence[k.index] = 1;
  }
  return t;
}
