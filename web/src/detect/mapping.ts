/**
 * From MediaPipe Face Mesh landmarks to the thesis's 26 mouth points
 * (Huang 2009, §2.3 Fig. 2.4–2.5; point order of `wasm/src/points.rs` `NAMES`).
 *
 * "Left" is the smaller image x, as in the thesis. On a non-mirrored photo
 * the subject's right mouth corner (Face Mesh 61) is the image-left one (8.4).
 *
 * Face Mesh lip contours used, listed from image left to image right:
 *
 * | contour | landmarks |
 * |---|---|
 * | outer upper | 61 185 40 39 37 0 267 269 270 409 291 |
 * | outer lower | 61 146 91 181 84 17 314 405 321 375 291 |
 * | inner upper | 78 191 80 81 82 13 312 311 310 415 308 |
 * | inner lower | 78 95 88 178 87 14 317 402 318 324 308 |
 *
 * ## The mapping
 * "at x = …" means: the point of the named contour (a polyline through its
 * landmarks, between the two given ends) whose x is that value; the x rules
 * are the X_start rules of §3.3.4. If the contour does not cross that x (a
 * strongly turned head), the point at the same fraction of the contour's arc
 * length is taken instead.
 *
 * | thesis point | from Face Mesh |
 * |---|---|
 * | 8.4 left corner | 61 |
 * | 8.6 | outer upper 61→37 at x = avg(8.4.x, 8.9.x) (§3.3.4 (3)) |
 * | 8.9 left peak of the upper lip | 37 |
 * | 8.1 top of the upper lip | 0 |
 * | 8.10 right peak | 267 |
 * | 8.5 | outer upper 267→291 at x = avg(8.10.x, 8.3.x) (§3.3.4 (4)) |
 * | 8.3 right corner | 291 |
 * | P84_88 | outer lower 61→17 at x = 8.4.x + ¼(8.2.x − 8.4.x) (§3.3.4 (5)) |
 * | 8.8 | outer lower 61→17 at x = avg(8.4.x, 8.1.x) (§3.3.4 (1)) |
 * | P88_82 | outer lower 61→17 at x = 8.4.x + ¾(8.2.x − 8.4.x) (§3.3.4 (6)) |
 * | 8.2 bottom of the lower lip | 17 |
 * | P82_87 | outer lower 17→291 at x = 8.2.x + ¼(8.3.x − 8.2.x) (§3.3.4 (7)) |
 * | 8.7 | outer lower 17→291 at x = avg(8.1.x, 8.3.x) (§3.3.4 (2)) |
 * | P87_83 | outer lower 17→291 at x = 8.2.x + ¾(8.3.x − 8.2.x) (§3.3.4 (8)) |
 * | 2.4 left inner corner | 78 |
 * | 2.7 | inner upper 78→13 at x = avg(8.4.x, 8.1.x) (§3.3.4 (1)) |
 * | 2.2 middle of the inner upper lip | 13 |
 * | 2.6 | inner upper 13→308 at x = avg(8.1.x, 8.3.x) (§3.3.4 (2)) |
 * | 2.5 right inner corner | 308 |
 * | 2.9 | inner lower 78→14 at x = avg(8.4.x, 8.1.x) (§3.3.4 (1)) |
 * | 2.3 middle of the inner lower lip | 14 |
 * | 2.8 | inner lower 14→308 at x = avg(8.1.x, 8.3.x) (§3.3.4 (2)) |
 * | 2.1 chin | 152 |
 * | 10.8 left cheek | 207 |
 * | 10.7 right cheek | 427 |
 * | 9.15 nose base | 2 |
 *
 * 8.4, 8.3, 8.1, 8.2, 2.2, 2.3, 8.9, 8.10 and 2.1 use the indices of the
 * fixtures' reference landmarks. 9.15 is MPEG-4's nose base (subnasale),
 * Face Mesh 2, the bottom of the columella (164 lies lower, on the philtrum).
 * The thesis does not say where 10.8/10.7 lie; its §4.4.1–4.4.2 use only
 * their x, as the side edges of the warped region beside the mouth corners,
 * and §4.4.2 shrinks them to a third of their distance from the corners.
 * 207/427 are the cheek landmarks that lie where the template of
 * `points.rs` puts the cheeks (about 1.8 mouth half-widths out from the
 * centre, a little above the corners), inside the face outline on frontal
 * faces — measured on the fixture photos and frames.
 */

/** Number of thesis points. */
export const N_POINTS = 26;

/** The thesis's names in index order (same as `wasm/src/points.rs` `NAMES`). */
export const POINT_NAMES: readonly string[] = [
  '8.4',
  '8.6',
  '8.9',
  '8.1',
  '8.10',
  '8.5',
  '8.3',
  'P84_88',
  '8.8',
  'P88_82',
  '8.2',
  'P82_87',
  '8.7',
  'P87_83',
  '2.4',
  '2.7',
  '2.2',
  '2.6',
  '2.5',
  '2.9',
  '2.3',
  '2.8',
  '2.1',
  '10.8',
  '10.7',
  '9.15',
];

/** Face Mesh lip contours, image left to image right (see the table above). */
export const OUTER_UPPER = [61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291] as const;
export const OUTER_LOWER = [61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291] as const;
export const INNER_UPPER = [78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308] as const;
export const INNER_LOWER = [78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308] as const;

/** Face Mesh indices of the points taken as they are. */
export const DIRECT = {
  '8.4': 61,
  '8.9': 37,
  '8.1': 0,
  '8.10': 267,
  '8.3': 291,
  '8.2': 17,
  '2.4': 78,
  '2.2': 13,
  '2.5': 308,
  '2.3': 14,
  '2.1': 152,
  '10.8': 207,
  '10.7': 427,
  '9.15': 2,
} as const;

/** Landmarks that do not move when speaking (the fixtures' anchors, which the eval's head scale uses). */
export const ANCHORS = { nose: 1, eyeL: 33, eyeR: 263 } as const;

/**
 * Rigid landmarks for the head's motion in guided tracking (the engine's
 * `landmark_head`): the four eye corners (33, 133, 362, 263; not the lids,
 * which blink), the nose bridge and tip (168, 6, 197, 195, 5, 4), the
 * forehead (10, 151, 9) and the temples (127, 356). Nothing below the nose:
 * the lips, cheeks and jaw move when speaking; the brows move with expression.
 */
export const RIGID = [33, 133, 362, 263, 168, 6, 197, 195, 5, 4, 10, 151, 9, 127, 356] as const;

/** Numbers a frame for the `RIGID` landmarks: x, y each. */
export const RIGID_NUMBERS = 2 * RIGID.length;

/** x, y of the `RIGID` landmarks, scaled by (sx, sy), into `out` from `at` (2 × `RIGID.length` numbers). */
export function rigidPoints(l: ArrayLike<number>, out: Float32Array, at = 0, sx = 1, sy = 1): void {
  RIGID.forEach((i, k) => {
    out[at + 2 * k] = l[i * LANDMARK_STRIDE] * sx;
    out[at + 2 * k + 1] = l[i * LANDMARK_STRIDE + 1] * sy;
  });
}

/** Raw landmarks are stored x, y, z per landmark (z in the same pixel scale as x). */
export const LANDMARK_STRIDE = 3;

/** Face Mesh without iris refinement has 468 landmarks; with it, 478. */
export const MIN_LANDMARKS = 468;

type Pt = [number, number];

function lm(l: ArrayLike<number>, i: number): Pt {
  return [l[i * LANDMARK_STRIDE], l[i * LANDMARK_STRIDE + 1]];
}

/**
 * The point of the polyline through `idx` (a contour slice) whose x is `tx`;
 * if the polyline never crosses `tx`, the point at the same fraction of its
 * arc length as `tx` is of the way from its first to its last x.
 */
export function pointAtX(l: ArrayLike<number>, idx: readonly number[], tx: number): Pt {
  const pts = idx.map((i) => lm(l, i));
  for (let k = 0; k + 1 < pts.length; k++) {
    const [x0, y0] = pts[k];
    const [x1, y1] = pts[k + 1];
    if ((x0 - tx) * (x1 - tx) <= 0 && x0 !== x1) {
      const t = (tx - x0) / (x1 - x0);
      return [tx, y0 + t * (y1 - y0)];
    }
  }
  const first = pts[0];
  const last = pts[pts.length - 1];
  const span = last[0] - first[0];
  const frac = span === 0 ? 0.5 : Math.min(1, Math.max(0, (tx - first[0]) / span));
  return pointAtArcFraction(pts, frac);
}

function pointAtArcFraction(pts: Pt[], frac: number): Pt {
  const seg: number[] = [];
  let total = 0;
  for (let k = 0; k + 1 < pts.length; k++) {
    const d = Math.hypot(pts[k + 1][0] - pts[k][0], pts[k + 1][1] - pts[k][1]);
    seg.push(d);
    total += d;
  }
  if (total === 0) return [pts[0][0], pts[0][1]];
  let want = frac * total;
  for (let k = 0; k < seg.length; k++) {
    if (want <= seg[k] || k === seg.length - 1) {
      const t = seg[k] === 0 ? 0 : Math.min(1, want / seg[k]);
      return [pts[k][0] + t * (pts[k + 1][0] - pts[k][0]), pts[k][1] + t * (pts[k + 1][1] - pts[k][1])];
    }
    want -= seg[k];
  }
  return [pts[pts.length - 1][0], pts[pts.length - 1][1]];
}

/** The slice of `contour` from landmark `a` to landmark `b` (both included). */
function slice(contour: readonly number[], a: number, b: number): number[] {
  const i = contour.indexOf(a);
  const j = contour.indexOf(b);
  return contour.slice(Math.min(i, j), Math.max(i, j) + 1);
}

/**
 * The 26 thesis points (52 numbers, x then y, in `POINT_NAMES` order) from
 * Face Mesh landmarks in pixels (`LANDMARK_STRIDE` numbers per landmark).
 */
export function mapLandmarks(l: ArrayLike<number>): Float32Array {
  if (l.length < MIN_LANDMARKS * LANDMARK_STRIDE) {
    throw new Error(`expected at least ${MIN_LANDMARKS} landmarks, got ${Math.floor(l.length / LANDMARK_STRIDE)}`);
  }
  const d = (name: keyof typeof DIRECT): Pt => lm(l, DIRECT[name]);
  const p84 = d('8.4');
  const p83 = d('8.3');
  const p81 = d('8.1');
  const p82 = d('8.2');
  const p89 = d('8.9');
  const p810 = d('8.10');
  const leftMid = (p84[0] + p81[0]) / 2; // §3.3.4 (1)
  const rightMid = (p81[0] + p83[0]) / 2; // §3.3.4 (2)
  const lowL = slice(OUTER_LOWER, 61, 17);
  const lowR = slice(OUTER_LOWER, 17, 291);
  const inUpL = slice(INNER_UPPER, 78, 13);
  const inUpR = slice(INNER_UPPER, 13, 308);
  const inLoL = slice(INNER_LOWER, 78, 14);
  const inLoR = slice(INNER_LOWER, 14, 308);
  const byName: Record<string, Pt> = {
    '8.4': p84,
    '8.6': pointAtX(l, slice(OUTER_UPPER, 61, 37), (p84[0] + p89[0]) / 2),
    '8.9': p89,
    '8.1': p81,
    '8.10': p810,
    '8.5': pointAtX(l, slice(OUTER_UPPER, 267, 291), (p810[0] + p83[0]) / 2),
    '8.3': p83,
    P84_88: pointAtX(l, lowL, p84[0] + 0.25 * (p82[0] - p84[0])),
    '8.8': pointAtX(l, lowL, leftMid),
    P88_82: pointAtX(l, lowL, p84[0] + 0.75 * (p82[0] - p84[0])),
    '8.2': p82,
    P82_87: pointAtX(l, lowR, p82[0] + 0.25 * (p83[0] - p82[0])),
    '8.7': pointAtX(l, lowR, rightMid),
    P87_83: pointAtX(l, lowR, p82[0] + 0.75 * (p83[0] - p82[0])),
    '2.4': d('2.4'),
    '2.7': pointAtX(l, inUpL, leftMid),
    '2.2': d('2.2'),
    '2.6': pointAtX(l, inUpR, rightMid),
    '2.5': d('2.5'),
    '2.9': pointAtX(l, inLoL, leftMid),
    '2.3': d('2.3'),
    '2.8': pointAtX(l, inLoR, rightMid),
    '2.1': d('2.1'),
    '10.8': d('10.8'),
    '10.7': d('10.7'),
    '9.15': d('9.15'),
  };
  const out = new Float32Array(2 * N_POINTS);
  POINT_NAMES.forEach((name, i) => {
    out[2 * i] = byName[name][0];
    out[2 * i + 1] = byName[name][1];
  });
  return out;
}

/**
 * A plausibility score in [0, 1] for mapped points (MediaPipe's legacy Face
 * Mesh reports no confidence of its own): the fraction of the 26 points that
 * lie inside the image, times the frontality of the face (the smaller over the
 * larger of the nose-to-eye-corner distances, 1 for a frontal face), times ½
 * when the lips are out of order (corners crossed, lower lip above the upper
 * lip, chin above the lips, nose base below them). Not a probability.
 */
export function plausibility(points: Float32Array, l: ArrayLike<number>, width: number, height: number): number {
  let inside = 0;
  for (let i = 0; i < N_POINTS; i++) {
    const x = points[2 * i];
    const y = points[2 * i + 1];
    if (Number.isFinite(x) && Number.isFinite(y) && x >= 0 && y >= 0 && x <= width && y <= height) inside++;
  }
  const nose = lm(l, ANCHORS.nose);
  const dl = Math.hypot(nose[0] - lm(l, ANCHORS.eyeL)[0], nose[1] - lm(l, ANCHORS.eyeL)[1]);
  const dr = Math.hypot(nose[0] - lm(l, ANCHORS.eyeR)[0], nose[1] - lm(l, ANCHORS.eyeR)[1]);
  const frontal = Math.max(dl, dr) > 0 ? Math.min(dl, dr) / Math.max(dl, dr) : 0;
  const y = (name: string) => points[2 * POINT_NAMES.indexOf(name) + 1];
  const x = (name: string) => points[2 * POINT_NAMES.indexOf(name)];
  const ordered = x('8.4') < x('8.3') && y('8.1') < y('8.2') && y('8.2') < y('2.1') && y('9.15') < y('8.1');
  return (inside / N_POINTS) * frontal * (ordered ? 1 : 0.5);
}
