/**
 * `.face.json` points files (the thesis kept its points in a text file `*.face`, §5.1):
 * `{"format": "talkface.face/1", "width": W, "height": H, "points": {"8.4": [x, y], …}}`.
 * A file may hold only some points (at least 8.4, 8.3, 8.1, 8.2); the rest are
 * filled by the engine from the template fitted to those given.
 */

export const FACE_FORMAT = 'talkface.face/1';
export const REQUIRED = ['8.4', '8.3', '8.1', '8.2'];

export interface PartialPoints {
  names: string[];
  xy: Float32Array;
  complete: boolean;
}

/**
 * Reads a points file for an image of `width`×`height`. `originalSize` is the
 * size before the page scaled the image down (points for it are scaled too).
 * Throws an Error with a message for the person using the page.
 */
export function parseFaceFile(
  text: string,
  allNames: string[],
  width: number,
  height: number,
  originalSize?: { width: number; height: number },
): PartialPoints {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch {
    throw new Error('This is not a points file: it is not JSON (expected a .face.json file).');
  }
  if (!doc || typeof doc !== 'object') throw new Error('This is not a points file (expected a .face.json object).');
  const d = doc as Record<string, unknown>;
  if (d.format !== FACE_FORMAT) {
    throw new Error(
      `This is not a talkface points file (its "format" is ${JSON.stringify(d.format ?? null)}, expected "${FACE_FORMAT}").`,
    );
  }
  const fw = Number(d.width);
  const fh = Number(d.height);
  if (!(fw > 0 && fh > 0)) throw new Error('The points file has no valid "width" and "height".');
  let sx = 1;
  let sy = 1;
  if (fw !== width || fh !== height) {
    if (originalSize && fw === originalSize.width && fh === originalSize.height) {
      sx = width / fw;
      sy = height / fh;
    } else {
      throw new Error(
        `This points file is for a ${fw}×${fh} image, but this image is ${width}×${height}: it belongs to another image.`,
      );
    }
  }
  const pts = d.points;
  if (!pts || typeof pts !== 'object' || Array.isArray(pts)) throw new Error('The points file has no "points" object.');
  const names: string[] = [];
  const xy: number[] = [];
  const unknown: string[] = [];
  for (const [name, v] of Object.entries(pts as Record<string, unknown>)) {
    if (!allNames.includes(name)) {
      unknown.push(name);
      continue;
    }
    if (!Array.isArray(v) || v.length < 2 || !Number.isFinite(Number(v[0])) || !Number.isFinite(Number(v[1]))) {
      throw new Error(`Point ${name} in the points file is not a pair of numbers.`);
    }
    names.push(name);
    xy.push(Number(v[0]) * sx, Number(v[1]) * sy);
  }
  if (unknown.length) throw new Error(`The points file names unknown points: ${unknown.slice(0, 6).join(', ')}.`);
  const missing = REQUIRED.filter((n) => !names.includes(n));
  if (missing.length)
    throw new Error(`The points file must give at least 8.4, 8.3, 8.1 and 8.2; missing ${missing.join(', ')}.`);
  const crossed = crossedPair(names, xy);
  if (crossed)
    throw new Error(`The points in this file are crossed: ${crossed}. Swap them (or place the points again).`);
  return { names, xy: new Float32Array(xy), complete: allNames.every((n) => names.includes(n)) };
}

/**
 * Pairs whose order in the image every face has (§5.1, the mouth points of Figure 5.1): the
 * left mouth corner left of the right one, the upper lip above the lower one. A file that breaks
 * one was made upside down or with points swapped; the compositing would draw such a mouth flipped.
 * (The inner lips are not checked: on a closed mouth they touch, and may cross by a fraction of a pixel.)
 */
const ORDERED: [string, string, 'x' | 'y', string, string][] = [
  ['8.4', '8.3', 'x', 'left mouth corner', 'right mouth corner'],
  ['8.1', '8.2', 'y', 'top of the upper lip', 'bottom of the lower lip'],
];

/** The first pair of `ORDERED` the points break, in words, or null. */
function crossedPair(names: string[], xy: number[]): string | null {
  const at = (n: string) => names.indexOf(n);
  for (const [a, b, axis, aName, bName] of ORDERED) {
    const i = at(a);
    const j = at(b);
    if (i < 0 || j < 0) continue;
    const k = axis === 'x' ? 0 : 1;
    if (xy[2 * i + k] > xy[2 * j + k]) {
      return axis === 'x' ? `${a} (${aName}) is right of ${b} (${bName})` : `${a} (${aName}) is below ${b} (${bName})`;
    }
  }
  return null;
}

/** Orders a complete set by the model's names. */
export function orderPoints(p: PartialPoints, allNames: string[]): Float32Array {
  const out = new Float32Array(allNames.length * 2);
  allNames.forEach((n, i) => {
    const k = p.names.indexOf(n);
    out[2 * i] = p.xy[2 * k];
    out[2 * i + 1] = p.xy[2 * k + 1];
  });
  return out;
}

export function faceFileText(points: Float32Array, names: string[], width: number, height: number): string {
  const obj: Record<string, [number, number]> = {};
  names.forEach((n, i) => {
    obj[n] = [round(points[2 * i]), round(points[2 * i + 1])];
  });
  return JSON.stringify({ format: FACE_FORMAT, width, height, points: obj }, null, 1) + '\n';
}

function round(v: number): number {
  return Math.round(v * 100) / 100;
}
