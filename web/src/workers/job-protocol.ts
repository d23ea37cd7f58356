/**
 * The job worker's protocol: one worker per job (tracking, or the WebM export);
 * cancelling terminates it.
 */
import type { TrackMode } from './engine';
import type { TrackChannel } from '../export/track-feed';
import type { VideoInfo } from '../media/video-io';
import type { PhotoPixels } from './media-protocol';

/** A key frame: its index and the 26 points placed on it (52 numbers, the video model's pixels). */
export interface TrackKey {
  index: number;
  points: Float32Array;
}

export interface TrackArgs {
  file: Blob;
  /** The reference frame and its points: the first key when `keys` is absent. */
  refIndex: number;
  refPoints: Float32Array;
  mode: TrackMode;
  edge: number;
  /**
   * Key frames, sorted by index (the reference frame is the first): each gap between two keys is
   * tracked forward from the left key and backward from the right one, blended by the position in
   * the gap; before the first key backward, after the last forward. Absent: just the reference.
   */
  keys?: TrackKey[];
  /** Only frames in [a, b) need tracking; the others are left NaN (points) and 0 (the rest). Absent: all. */
  range?: [number, number];
  /** `guided` mode: the engine's gain (absent: the engine's default). */
  guideGain?: number;
}

export interface TrackOutput {
  points: Float32Array; // frameCount × 52
  /** The head's similarity per frame (frameCount × 4; see `TrackStep.head`), reference frame → frame: with it the
   * compositor undoes the head's motion, 16 bytes a frame instead of a second set of points. */
  head: Float32Array;
  states: Uint8Array;
  closed: Uint8Array;
  changed: Uint8Array;
  mw0: Float32Array;
  mh0: Float32Array;
  /** Per frame, in [0, 1]: the engine's `TrackStep.confidence` (an engine without it: 1 where the detector found the face or did not run, 0.5 where it found none); key frames 1. */
  confidence: Float32Array;
  /** Per frame: 1 where the face detector found the face (`guided` mode; all 0 in the modes that run no detector). */
  found: Uint8Array;
  /** Frames whose tracked points the engine repaired from the detector (`TrackStep.guide` = `reacquired`). */
  reacquired: number;
  /** Frames actually decoded and tracked in `range` (the others repeat their neighbour's points). */
  decoded: number;
  /** The frames tracked: `range`, or [0, frameCount). */
  range: [number, number];
  /** The tracking mode that made these tracks (`robust` when `guided` was asked for but the detector cannot run). */
  mode: TrackMode;
  /** Why the face detector could not run (then `mode` is `robust`); null when it ran or was not needed. */
  detectorProblem: string | null;
  /** `guided` mode: frames whose detection pulled the points, and frames whose detection was ignored (too far off). */
  guidedFrames: number;
  guideRejected: number;
  /** `guided` mode: `head` follows the detector's rigid landmarks (the head's motion is compensated). */
  headFollowed: boolean;
  /** Where a tracked frame's time went in the worker, ms a frame (the bench reports them). */
  stages: TrackStages;
}

/** ms a tracked frame: waiting for the decoder and reading the RGBA, the face detector, the engine's tracker. */
export interface TrackStages {
  decode: number;
  detect: number;
  track: number;
}

export interface ExportArgs {
  file: Blob;
  photo: PhotoPixels;
  photoPoints: Float32Array;
  refPoints: Float32Array;
  /** The page's tracks (points and head per frame), streamed chunk by chunk (track-feed.ts). */
  tracks: TrackChannel;
  edge: number;
  hEdge: number;
  /** Name of the export file in OPFS (export-store.ts); the page deletes it on cancel. */
  outName?: string;
  /** The page's probe of `file` (its media worker's `probeVideo`); absent: the export probes it. */
  info?: VideoInfo;
}

/** Where a frame's time went in the export loop, ms a frame (the bench reports them). */
export interface ExportStages {
  /** Waiting for the decoder's next frame. */
  decode: number;
  /** Decoded frame → RGBA in the engine's input buffer. */
  copyIn: number;
  /** The engine's composition (`composeFrame`). */
  compose: number;
  /** Engine output → the VideoFrame handed to the encoder. */
  copyOut: number;
  /** Waiting on the encoder's (or the file's) backpressure. */
  encodeWait: number;
}

export interface ExportOutput {
  /** The WebM on disk (OPFS); absent when it was kept in memory (`buffer`). */
  file?: File;
  buffer?: ArrayBuffer;
  sink: 'opfs' | 'memory';
  bytes: number;
  mime: string;
  codec: string;
  audio: boolean;
  notes: string[];
  frames: number;
  seconds: number;
  fps: number;
  composeMsPerFrame: number;
  stages: ExportStages;
  /** Why decoded frames went through a canvas rather than `copyTo` (null when they did not). */
  copyFallback: string | null;
}

export type JobApi = {
  /** Tracks the 26 points through the video model (thesis ch. 3), with progress. */
  track(a: TrackArgs): TrackOutput;
  /** Composes every frame (ch. 4) and encodes the WebM, with progress. */
  export(a: ExportArgs): ExportOutput;
};
