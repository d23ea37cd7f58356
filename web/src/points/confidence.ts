/**
 * How sure the tracker is of each frame: `confidence` (0–1 a frame) comes with
 * the tracks; a frame below `lowConfidence()` is doubtful, and the timeline
 * marks it for review. The engine owns the formula and the threshold
 * (`confidence::LOW`); the page learns it when the engine loads (`setLowConfidence`).
 */

let low = Number.NaN;

/** Below this a frame's confidence is low: the frame is doubtful (NaN until the engine has loaded). */
export function lowConfidence(): number {
  return low;
}

/** Sets the threshold the engine reported. */
export function setLowConfidence(v: number): void {
  low = v;
}

/** Whether frame `i` is doubtful (no confidence, or NaN: not doubtful). */
export function isDoubtful(confidence: ArrayLike<number> | undefined, i: number): boolean {
  return !!confidence && confidence[i] < low;
}

/**
 * The next doubtful frame after `from` (`dir` 1) or before it (`dir` −1), wrapping
 * around the clip; −1 when no frame is doubtful. A run of doubtful frames counts
 * once: the search skips the rest of the run `from` is in.
 */
export function nextDoubtful(confidence: ArrayLike<number> | undefined, from: number, dir: 1 | -1): number {
  const n = confidence?.length ?? 0;
  if (!confidence || !n) return -1;
  let i = Math.max(0, Math.min(n - 1, from));
  let steps = 0;
  while (steps < n && isDoubtful(confidence, i)) {
    i = (i + dir + n) % n;
    steps++;
  }
  for (; steps < 2 * n; steps++) {
    if (isDoubtful(confidence, i)) {
      if (dir === 1) return i;
      // Backwards: the start of that run.
      while (i > 0 && isDoubtful(confidence, i - 1)) i--;
      return i;
    }
    i = (i + dir + n) % n;
  }
  return -1;
}

/** The doubtful frames as runs `[first, last]` (for the timeline and for messages). */
export function doubtfulRuns(confidence: ArrayLike<number> | undefined): [number, number][] {
  const runs: [number, number][] = [];
  if (!confidence) return runs;
  for (let i = 0; i < confidence.length; i++) {
    if (!isDoubtful(confidence, i)) continue;
    const a = i;
    while (i + 1 < confidence.length && isDoubtful(confidence, i + 1)) i++;
    runs.push([a, i]);
  }
  return runs;
}
