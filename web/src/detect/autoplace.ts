/**
 * The page's side of automatic first placement: the face detector runs in the
 * points worker (detect/index.ts there, no DOM); this hands it the image and
 * turns its answer into one of the outcomes the page reports. The detector's
 * files (about 3 MB) come from the app's origin; `warmDetector` loads them
 * ahead of the first image.
 */
import type { ImageDetection } from '../workers/points-protocol';
import { CancelledError } from '../workers/rpc';
import { pointsBridge } from '../workers/spawn';

export type Placement =
  | Extract<ImageDetection, { kind: 'found' | 'none' | 'unavailable' }>
  /** `wanted()` said no once the detector was up: nothing was run. */
  | { kind: 'stale' };

let warm: Promise<unknown> | null = null;

/** Loads the detector in the points worker (once; again after the worker was restarted by a failure). */
export function warmDetector(): void {
  warm ??= pointsBridge.call('warmDetector').catch(() => (warm = null));
}

/**
 * Finds the face in `source` (handed over to the worker: do not use it
 * afterwards) and proposes the 26 points (52 numbers, in the engine's
 * `NAMES` order, source pixels; not symmetrized). `wanted` is asked once the
 * detector is loaded: when the answer is no longer wanted, nothing runs.
 */
export async function placePoints(source: ImageBitmap, wanted: () => boolean = () => true): Promise<Placement> {
  warmDetector();
  await warm;
  if (!wanted()) {
    source.close();
    return { kind: 'stale' };
  }
  try {
    return await pointsBridge.call('detect', { image: source }, { transfer: [source] });
  } catch (e) {
    if (e instanceof CancelledError) throw e;
    return { kind: 'unavailable', reason: `the face detector failed (${e instanceof Error ? e.message : String(e)})` };
  }
}
