/**
 * What the preview and the export compose on each frame: the tracks, made safe by the engine's
 * `hold` module (`safeTrack`). Doubtful frames (confidence below the engine's low threshold)
 * hold or interpolate the confident frames' mouth shapes, ramped; more than 0.5 s without a face
 * eases to the reference frame's (neutral) mouth. The raw tracks stay what the editor shows.
 */
import { fmt } from '../app/dom';
import { state } from '../app/store';
import { pointsBridge } from '../workers/spawn';
import type { Tracks } from './keyframes';

export interface ComposePlan {
  /** The tracks this plan was made from. */
  tracks: Tracks;
  /** The points to compose, 52 numbers a frame (head motion as in `tracks.head`). */
  points: Float32Array;
  /** Per frame: 0 its own points, 1 held or interpolated, 2 eased towards the neutral mouth. */
  held: Uint8Array;
  /** Runs of changed frames, [start, end). */
  ranges: [number, number][];
}

let plan: ComposePlan | null = null;
let pending: Promise<ComposePlan | null> = Promise.resolve(null);

/**
 * Starts planning for `t` (call on every change of the tracks); `onReady` runs when the plan for
 * these tracks is in hand, unless the tracks changed meanwhile.
 */
export function planCompose(t: Tracks | null, onReady: (p: ComposePlan | null) => void): void {
  plan = null;
  pending = makePlan(t).then(
    (p) => {
      if (state.tracks !== t) return null;
      plan = p;
      onReady(p);
      return p;
    },
    () => null, // the raw tracks are composed; `makePlan` only fails on tracks the engine refuses
  );
}

/** The plan for the current tracks, once made (null: none needed, or the tracks changed). */
export async function currentPlan(): Promise<ComposePlan | null> {
  await pending;
  return plan?.tracks === state.tracks ? plan : null;
}

/** The points the compositor should use for the current tracks, as far as known now. */
export function composePoints(t: Tracks): Float32Array {
  return plan?.tracks === t ? plan.points : t.points;
}

async function makePlan(t: Tracks | null): Promise<ComposePlan | null> {
  if (!t || !t.confidence || !state.video || !state.refPoints) return null;
  const n = t.states.length;
  const confidence = Float32Array.from(t.confidence, (c) => (Number.isFinite(c) ? c : 1));
  // Without a detector there is no evidence that the face is absent.
  const found = t.found && t.mode === 'guided' ? t.found.slice() : new Uint8Array(n).fill(1);
  const r = await pointsBridge.call('safeTrack', {
    points: t.points,
    head: t.head,
    confidence,
    found,
    fps: state.video.info.fps || 30,
    neutral: state.refPoints,
  });
  return { tracks: t, ...r };
}

/** `m:ss.s` of frame `i`. */
function time(i: number, fps: number): string {
  const s = i / fps;
  const m = Math.floor(s / 60);
  return `${m}:${(s - 60 * m).toFixed(1).padStart(4, '0')}`;
}

/**
 * The warning for a plan's changed frames (empty when none): the time ranges held and eased, and
 * the share of the frames where the face was found that had to be held.
 */
export function planWarning(p: ComposePlan, fps: number): string {
  if (p.ranges.length === 0) return '';
  const held = p.held.reduce((c, h) => c + (h === 1 ? 1 : 0), 0);
  const eased = p.held.reduce((c, h) => c + (h === 2 ? 1 : 0), 0);
  const list = p.ranges
    .slice(0, 8)
    .map(([a, b]) => (b - a > 1 ? `${time(a, fps)}–${time(b - 1, fps)}` : time(a, fps)))
    .join(', ');
  const more = p.ranges.length > 8 ? ` and ${p.ranges.length - 8} more` : '';
  const parts: string[] = [];
  if (held) parts.push(`${held} doubtful frame${held === 1 ? '' : 's'} hold the nearest sure mouth shape`);
  if (eased) parts.push(`${eased} frame${eased === 1 ? '' : 's'} without a face ease to the photo's own mouth`);
  return `${parts.join('; ')} (${fmt((100 * (held + eased)) / p.held.length)} % of the clip) at ${list}${more}. Press N to visit them; fix one by dragging its points.`;
}
