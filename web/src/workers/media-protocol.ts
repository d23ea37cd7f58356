/**
 * The media worker's protocol: one per loaded video model; single frames for
 * the editor and timeline, the talking photo composed for display, the
 * playback stream (`play`, then `frame` events paced by `clock`), the audio.
 */
import type { TrackChannel } from '../export/track-feed';
import type { VideoInfo } from '../media/video-io';

export interface PhotoPixels {
  rgba: Uint8Array;
  width: number;
  height: number;
}

/** What the display compositor composes with (see media.worker.ts). */
export interface ComposerArgs {
  photoPoints: Float32Array;
  refPoints: Float32Array;
  refIndex: number;
  edge: number;
  hEdge: number;
}

export interface FrameReply {
  index: number;
  frame: ImageBitmap;
  result: ImageBitmap | null;
  composeError?: string | null;
}

/** A frame of the playback stream, of the page's playback `gen`. */
export interface PlayFrame extends FrameReply {
  gen: number;
}

export interface DecodedAudio {
  sampleRate: number;
  channels: Float32Array[];
  /** Seconds of the first sample. */
  start: number;
}

export type MediaApi = {
  open(a: { file: Blob }): { info: VideoInfo };
  frame(a: { index: number }): FrameReply;
  /** One frame on a canvas of its own, for the page's face detector. */
  still(a: { index: number }): { index: number; bitmap: ImageBitmap };
  rgba(a: { index: number }): PhotoPixels;
  audio(a: void): DecodedAudio | null;
  setPhoto(a: PhotoPixels | null): void;
  setComposer(a: ComposerArgs | null): void;
  /** The page's tracks as a channel to read them from (track-feed.ts), or null: none. */
  setTracks(a: { tracks: TrackChannel } | null): void;
  clock(a: { index: number }): void;
  stop(a: void): void;
  play(a: { from: number; gen: number }): null;
};

export type MediaEvents = {
  frame: PlayFrame;
  ended: { gen: number };
  error: string;
};
