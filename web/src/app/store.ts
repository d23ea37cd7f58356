/**
 * The page's state, in one typed store: what is loaded (photo, video model,
 * point model), the reference frame and its points, the tracks, the frame
 * shown, the running job; and the workers the page talks to. `state` is
 * read-only: every change goes through `setState`, so a reader finds each
 * writer by searching for it.
 */
import type { VideoInfo } from '../media/video-io';
import type { WorkerBridge } from '../workers/bridge';
import type { Key, Tracks } from '../points/keyframes';
import type { JobApi } from '../workers/job-protocol';
import type { MediaApi, MediaEvents } from '../workers/media-protocol';
import type { PointModelInfo } from '../workers/points-protocol';

export interface Photo {
  bitmap: ImageBitmap;
  rgba: Uint8Array;
  width: number;
  height: number;
  name: string;
  original: { width: number; height: number };
}

export interface Video {
  file: Blob;
  name: string;
  info: VideoInfo;
}

export type Busy = null | 'track' | 'export';

export interface AppState {
  model: PointModelInfo | null;
  photo: Photo | null;
  video: Video | null;
  /** The frame tracking starts from, whose points the user places. */
  refIndex: number;
  refPoints: Float32Array | null;
  /** The other key frames (points the user set on frames other than the reference), sorted; immutable, replaced on change. */
  keys: readonly Key[];
  tracks: Tracks | null;
  /** The frame shown. */
  current: number;
  busy: Busy;
  /** The built-in example is what is loaded. */
  example: boolean;
  /** The video model's audio for playback, and the time of its first sample. */
  audio: AudioBuffer | null;
  audioStart: number;
}

const current: AppState = {
  model: null,
  photo: null,
  video: null,
  refIndex: 0,
  refPoints: null,
  keys: [],
  tracks: null,
  current: 0,
  busy: null,
  example: false,
  audio: null,
  audioStart: 0,
};

export const state: Readonly<AppState> = current;

export function setState(patch: Partial<AppState>): void {
  Object.assign(current, patch);
}

/** Every key frame, the reference frame first among them (its points: `refPoints`), sorted by frame. */
export function allKeys(): Key[] {
  const keys = state.keys.filter((k) => k.index !== state.refIndex);
  if (state.refPoints) keys.push({ index: state.refIndex, points: state.refPoints });
  return keys.sort((a, b) => a.index - b.index);
}

export type MediaBridge = WorkerBridge<MediaApi, MediaEvents>;
export type JobBridge = WorkerBridge<JobApi>;

/** The workers of the loaded video model and of the running job (the points worker lives as long as the page). */
export interface Jobs {
  /** The loaded video model's media worker. */
  media: MediaBridge | null;
  /** The running tracking or export job. */
  job: JobBridge | null;
  /** A video model being read (it becomes `media` once read). */
  probing: MediaBridge | null;
}

export const jobs: Jobs = { media: null, job: null, probing: null };

/** Stops the running job. */
export function stopJob(): void {
  jobs.job?.terminate();
}

/** Cancels what the Cancel button shows for: the job, or the reading of a video. */
export function cancelRunning(): void {
  (jobs.job ?? jobs.probing)?.terminate();
}

/** Terminates the running job and lets its clean-up run. */
export async function cancelJob(): Promise<void> {
  stopJob();
  await new Promise((r) => setTimeout(r, 0));
}
