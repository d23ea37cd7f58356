/**
 * The tracks JSON, format `talkface.tracks/1` (fields in web/README.md): written
 * from the page's tracks and read back, checked against the clip it is loaded
 * for. Pure: no page state, so Node tests read it too.
 */
import type { TrackMode } from '../workers/engine';
import type { Key, Tracks } from './keyframes';

export const TRACKS_FORMAT = 'talkface.tracks/1';

const MODES: readonly TrackMode[] = ['robust', 'guided', 'stabilized', 'thesis', 'fixed'];

/** The clip a tracks file is written for or loaded into (display pixels: see web/README.md). */
export interface Clip {
  width: number;
  height: number;
  frameCount: number;
  fps: number;
}

/** What a tracks file gives the page. */
export interface LoadedTracks {
  tracks: Tracks;
  refIndex: number;
  /** Every key, the reference frame's among them, sorted. */
  keys: Key[];
}

/** A tracks file refused; the message is for the person using the page. */
export class TracksFileError extends Error {}

const r2 = (v: number) => Math.round(v * 100) / 100;
const r3 = (v: number) => Math.round(v * 1000) / 1000;
const r5 = (v: number) => Math.round(v * 1e5) / 1e5;

function pairs(xy: ArrayLike<number>, at: number): number[][] {
  const f: number[][] = [];
  for (let k = 0; k < 26; k++) f.push([r2(xy[at + 2 * k]), r2(xy[at + 2 * k + 1])]);
  return f;
}

/** The document for `t` (names: the point model's 26 names, in the engine's order). */
export function tracksDocument(
  t: Tracks,
  names: readonly string[],
  clip: Clip,
  refIndex: number,
  keys: readonly Key[],
) {
  const n = t.states.length;
  const frames: number[][][] = [];
  const head: number[][] = [];
  for (let i = 0; i < n; i++) {
    frames.push(pairs(t.points, i * 52));
    head.push(Array.from(t.head.subarray(i * 4, i * 4 + 4), r5));
  }
  return {
    format: TRACKS_FORMAT,
    points: [...names],
    fps: clip.fps,
    width: clip.width,
    height: clip.height,
    frameCount: n,
    referenceFrame: refIndex,
    mode: t.mode,
    frames,
    head,
    states: Array.from(t.states, (s) => (s === 1 ? 'closing' : 'opening')),
    closedShapes: Array.from(t.closed),
    mw0: Array.from(t.mw0, r2),
    mh0: Array.from(t.mh0, r2),
    ...(t.confidence ? { confidence: Array.from(t.confidence, (c) => (Number.isFinite(c) ? r3(c) : null)) } : {}),
    ...(t.found && t.mode === 'guided' ? { faceFound: Array.from(t.found, (f) => (f ? 1 : 0)) } : {}),
    keyframes: keys.map((k) => ({ frame: k.index, points: pairs(k.points, 0) })),
  };
}

function fail(msg: string): never {
  throw new TracksFileError(msg);
}

function numbers(v: unknown, len: number, what: string, finite = true): number[] {
  if (!Array.isArray(v) || v.length !== len) fail(`"${what}" must list ${len} numbers.`);
  return v.map((x, i) => {
    if (x === null && !finite) return NaN;
    if (typeof x !== 'number' || !Number.isFinite(x)) fail(`"${what}" has a value that is not a number at ${i}.`);
    return x;
  });
}

/** 26 [x, y] pairs in the file's point order → 52 numbers in the engine's order (`order[k]`: the file's index of point k). */
function points26(v: unknown, order: number[], clip: Clip, what: string): Float32Array {
  if (!Array.isArray(v) || v.length !== 26) fail(`${what} must have 26 points of [x, y].`);
  const out = new Float32Array(52);
  order.forEach((j, k) => {
    const p = v[j];
    if (!Array.isArray(p) || p.length !== 2 || !p.every((c) => typeof c === 'number' && Number.isFinite(c)))
      fail(`${what}: point ${k + 1} is not [x, y].`);
    const [x, y] = p as number[];
    if (x < -clip.width || x > 2 * clip.width || y < -clip.height || y > 2 * clip.height)
      fail(`${what}: point ${k + 1} (${x}, ${y}) is far outside the ${clip.width}×${clip.height} frame.`);
    out[2 * k] = x;
    out[2 * k + 1] = y;
  });
  return out;
}

/** Reads `doc`'s header: the format, the clip it is for (refused when it is another), the point order. */
function header(d: Record<string, unknown>, names: readonly string[], clip: Clip): { n: number; order: number[] } {
  if (d.format !== TRACKS_FORMAT)
    fail(
      `This is not a talkface tracks file (its "format" is ${JSON.stringify(d.format ?? null)}, expected "${TRACKS_FORMAT}").`,
    );
  const frames = d.frames;
  if (!Array.isArray(frames)) fail('The tracks file has no "frames".');
  const n = frames.length;
  const w = Number(d.width);
  const h = Number(d.height);
  if (w !== clip.width || h !== clip.height || n !== clip.frameCount)
    fail(
      `These tracks are for another clip: ${w}×${h} with ${n} frames, but this video model is ${clip.width}×${clip.height} with ${clip.frameCount} frames. Nothing was changed.`,
    );
  const listed = d.points;
  if (!Array.isArray(listed) || listed.length !== 26) fail('The tracks file must name its 26 points ("points").');
  const order = names.map((name) => {
    const j = listed.indexOf(name);
    if (j < 0) fail(`The tracks file has no point ${name}.`);
    return j;
  });
  return { n, order };
}

/** Reads a tracks file for `clip`; throws TracksFileError (with a message) when it is not one or is for another clip. */
export function parseTracksFile(text: string, names: readonly string[], clip: Clip): LoadedTracks {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch {
    fail('This is not a tracks file: it is not JSON.');
  }
  if (!doc || typeof doc !== 'object' || Array.isArray(doc))
    fail('This is not a tracks file (expected a JSON object).');
  const d = doc as Record<string, unknown>;
  const { n, order } = header(d, names, clip);
  const mode = d.mode as TrackMode;
  if (!MODES.includes(mode)) fail(`The tracks file's "mode" ${JSON.stringify(d.mode ?? null)} is not a tracking mode.`);
  const refIndex = Number(d.referenceFrame);
  if (!Number.isInteger(refIndex) || refIndex < 0 || refIndex >= n)
    fail(`The tracks file's "referenceFrame" must be a frame from 0 to ${n - 1}.`);
  const points = new Float32Array(n * 52);
  (d.frames as unknown[]).forEach((f, i) => points.set(points26(f, order, clip, `Frame ${i}`), i * 52));
  const head = new Float32Array(n * 4);
  if (!Array.isArray(d.head) || d.head.length !== n) fail(`"head" must give ${n} frames of [a, b, tx, ty].`);
  d.head.forEach((hd, i) => head.set(numbers(hd, 4, `head[${i}]`), i * 4));
  if (!Array.isArray(d.states) || d.states.length !== n) fail(`"states" must give ${n} mouth states.`);
  const states = Uint8Array.from(d.states, (s, i) =>
    s === 'closing' ? 1 : s === 'opening' ? 0 : fail(`"states"[${i}] must be "opening" or "closing".`),
  );
  const closed = Uint8Array.from(numbers(d.closedShapes, n, 'closedShapes'), (v) => v & 7);
  const tracks: Tracks = {
    points,
    head,
    states,
    closed,
    changed: new Uint8Array(n),
    mw0: Float32Array.from(numbers(d.mw0, n, 'mw0')),
    mh0: Float32Array.from(numbers(d.mh0, n, 'mh0')),
    decoded: n,
    mode,
    guidedFrames: 0,
    guideRejected: 0,
    headFollowed: mode === 'guided',
  };
  if (d.confidence !== undefined) {
    const c = numbers(d.confidence, n, 'confidence', false);
    if (c.some((v) => v < 0 || v > 1)) fail('"confidence" values must lie between 0 and 1.');
    tracks.confidence = Float32Array.from(c);
  }
  if (d.faceFound !== undefined) {
    const f = numbers(d.faceFound, n, 'faceFound');
    if (f.some((v) => v !== 0 && v !== 1)) fail('"faceFound" values must be 0 or 1.');
    tracks.found = Uint8Array.from(f);
  }
  return { tracks, refIndex, keys: readKeys(d.keyframes, order, clip, points, refIndex) };
}

/** The file's keys (none listed: the reference frame alone), sorted, the reference frame's among them. */
function readKeys(v: unknown, order: number[], clip: Clip, points: Float32Array, refIndex: number): Key[] {
  if (v !== undefined && !Array.isArray(v)) fail('"keyframes" must be a list of {frame, points}.');
  const keys = new Map<number, Key>();
  for (const [j, k] of ((v as unknown[] | undefined) ?? []).entries()) {
    const o = (k ?? {}) as Record<string, unknown>;
    const index = Number(o.frame);
    if (!Number.isInteger(index) || index < 0 || index >= clip.frameCount)
      fail(`keyframes[${j}]: "frame" must be a frame from 0 to ${clip.frameCount - 1}.`);
    if (keys.has(index)) fail(`keyframes[${j}]: frame ${index} is listed twice.`);
    keys.set(index, { index, points: points26(o.points, order, clip, `Key frame ${index}`) });
  }
  if (!keys.has(refIndex))
    keys.set(refIndex, { index: refIndex, points: points.slice(refIndex * 52, refIndex * 52 + 52) });
  return [...keys.values()].sort((a, b) => a.index - b.index);
}
