/**
 * The job worker's protocol: one worker per job (tracking, or the WebM export);
 * cancelling terminates it.
 */
import type { TrackMode } from './engine';
import type { TrackChannel } from '../export/track-feed';
import type { VideoInfo } from '../media/video-io';
import type { PhotoPixels } from './media-protocol';

export interface TrackArgs {
  file: Blob;
  refIndex: number;
  refPoints: Float32Array;
  mode: TrackMode;
  edge: number;
  /** `guided` mode: the detector's points on every frame (frameCount × 52, NaN: no face; guide-pass.ts). */
  guide?: Float32Array;
  /** `guided` mode: the engine's gain (absent: the engine's default). */
  guideGain?: number;
  /** `guided` mode: the detector's rigid head landmarks on every frame (frameCount × `RIGID_NUMBERS`, NaN: no face). */
  guideRigid?: Float32Array;
}

export interface TrackOutput {
  points: Float32Array; // frameCount × 52
  /** The head's similarity per frame (frameCount × 4; see `TrackStep.head`): with it the
   * compositor undoes the head's motion, 16 bytes a frame instead of a second set of points. */
  head: Float32Array;
  states: Uint8Array;
  closed: Uint8Array;
  changed: Uint8Array;
  mw0: Float32Array;
  mh0: Float32Array;
  /** Frames actually decoded (the others repeat their neighbour's points). */
  decoded: number;
  /** The tracking mode that made these tracks. */
  mode: TrackMode;
  /** `guided` mode: frames whose detection pulled the points, and frames whose detection was ignored (too far off). */
  guidedFrames: number;
  guideRejected: number;
  /** `guided` mode: `head` follows the detector's rigid landmarks (the head's motion is compensated). */
  headFollowed: boolean;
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
