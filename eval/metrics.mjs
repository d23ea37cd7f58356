// The eval's measures (scripts/eval.mjs): tracking error statistics, the mouth-opening curve,
// Pearson correlation, PSNR outside a box. Plain functions over arrays; NaN marks a frame
// without a measurement and is left out.

/** The named reference points (../shared/fixtures/README.md), in the references' order. */
export const REF_POINTS = ['8.4', '8.3', '8.1', '8.2', '2.2', '2.3', '8.9', '8.10', '2.1'];

const finite = (xs) => xs.filter(Number.isFinite);

export function mean(xs) {
  const v = finite(xs);
  return v.length ? v.reduce((a, b) => a + b, 0) / v.length : NaN;
}

/** The q-quantile (0..1) with linear interpolation between order statistics. */
export function quantile(xs, q) {
  const v = finite(xs).sort((a, b) => a - b);
  if (!v.length) return NaN;
  const pos = (v.length - 1) * q;
  const lo = Math.floor(pos);
  const hi = Math.min(v.length - 1, lo + 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - lo);
}

/** Mean, p95 and the worst value with its index. */
export function summary(xs) {
  let worst = -Infinity;
  let at = -1;
  xs.forEach((x, i) => {
    if (Number.isFinite(x) && x > worst) {
      worst = x;
      at = i;
    }
  });
  return { mean: mean(xs), p95: quantile(xs, 0.95), worst: at >= 0 ? worst : NaN, worstFrame: at, n: finite(xs).length };
}

/** Pearson correlation over the indices where both are finite (NaN with < 3 pairs or no spread). */
export function pearson(a, b) {
  const xs = [];
  const ys = [];
  for (let i = 0; i < Math.min(a.length, b.length); i++) {
    if (Number.isFinite(a[i]) && Number.isFinite(b[i])) {
      xs.push(a[i]);
      ys.push(b[i]);
    }
  }
  if (xs.length < 3) return NaN;
  const mx = mean(xs);
  const my = mean(ys);
  let sxy = 0;
  let sxx = 0;
  let syy = 0;
  for (let i = 0; i < xs.length; i++) {
    sxy += (xs[i] - mx) * (ys[i] - my);
    sxx += (xs[i] - mx) ** 2;
    syy += (ys[i] - my) ** 2;
  }
  return sxx > 0 && syy > 0 ? sxy / Math.sqrt(sxx * syy) : NaN;
}

/** Mean absolute difference over the indices where both are finite. */
export function meanAbsDiff(a, b) {
  const d = [];
  for (let i = 0; i < Math.min(a.length, b.length); i++) d.push(Math.abs(a[i] - b[i]));
  return mean(d);
}

/**
 * Tracking error against a reference. `tracks` is the page's tracks JSON (26 named points per
 * frame), `ref` a normalized reference (`{ names, frames, face }`). Per named point: mean, p95,
 * worst (value and frame) of the Euclidean distance in pixels; overall: the same over all
 * point-frame pairs of the named points. Frames without a face in the reference are left out.
 */
export function trackingError(tracks, ref) {
  const n = Math.min(tracks.frames.length, ref.frames.length);
  const perPoint = {};
  const all = [];
  const perFrame = [];
  const names = ref.names.filter((name) => tracks.points.includes(name));
  for (const name of names) perPoint[name] = [];
  for (let f = 0; f < n; f++) {
    const usable = ref.face[f] !== false && Array.isArray(ref.frames[f]);
    let sum = 0;
    for (const name of names) {
      let e = NaN;
      if (usable) {
        const [x, y] = tracks.frames[f][tracks.points.indexOf(name)];
        const [rx, ry] = ref.frames[f][ref.names.indexOf(name)];
        e = Math.hypot(x - rx, y - ry);
      }
      perPoint[name].push(e);
      all.push(e);
      sum += e;
    }
    perFrame.push(sum / names.length);
  }
  const points = Object.fromEntries(names.map((name) => [name, summary(perPoint[name])]));
  const o = summary(all);
  const worstFrame = summary(perFrame);
  return {
    frames: n,
    framesCompared: finite(perFrame).length,
    points,
    overall: { mean: o.mean, p95: o.p95, worst: o.worst },
    worstFrame: { frame: worstFrame.worstFrame, meanPx: worstFrame.worst },
    perFrameMean: perFrame.map((v) => round(v, 3)),
  };
}

/**
 * Mouth-opening curve from named points per frame (`pts[f]` = `{ '2.2': [x, y], … }` or null):
 * the inner-lip gap 2.3.y − 2.2.y, divided by the mouth width 8.3.x − 8.4.x of frame `refFrame`.
 * Returns `{ gapPx, ratio, mw0, outer }` (`outer`: the outer-lip height 8.2.y − 8.1.y / the same width).
 */
export function openingCurve(pts, refFrame = 0) {
  const at = pts[refFrame];
  const mw0 = at ? at['8.3'][0] - at['8.4'][0] : NaN;
  const gapPx = pts.map((p) => (p ? p['2.3'][1] - p['2.2'][1] : NaN));
  // The outer-lip height 8.2.y − 8.1.y, a second view (it includes the lips' thickness).
  const outer = pts.map((p) => (p && p['8.2'] && p['8.1'] ? (p['8.2'][1] - p['8.1'][1]) / mw0 : NaN));
  return { mw0, gapPx, ratio: gapPx.map((g) => g / mw0), outer };
}

/**
 * The head's scale per frame relative to frame `refFrame`: the distance between the outer eye
 * corners (Face Mesh 33 and 263; `anchors[f]` = [nose x, y, left eye x, y, right eye x, y] or
 * null) over the same distance at `refFrame`; NaN where a frame has no anchors.
 */
export function headScale(anchors, refFrame = 0) {
  const eyes = (a) => (a ? Math.hypot(a[4] - a[2], a[5] - a[3]) : NaN);
  const d0 = eyes(anchors[refFrame]);
  return anchors.map((a) => eyes(a) / d0);
}

/**
 * What the engine made of the head's motion, from a tracks JSON's `head` ([a, b, tx, ty] per
 * frame, reference frame → frame): the range of its scale and rotation (degrees) and the largest
 * shift (px) it gives the mouth's centre `centre` ([x, y], e.g. the reference frame's mean point).
 * The identity throughout in modes that do not compensate the head.
 */
export function headSummary(head, centre) {
  const [cx, cy] = centre;
  const s = (head || []).map(([a, b]) => Math.hypot(a, b));
  const deg = (head || []).map(([a, b]) => (Math.atan2(b, a) * 180) / Math.PI);
  const shift = (head || []).map(([a, b, tx, ty]) => Math.hypot(a * cx - b * cy + tx - cx, b * cx + a * cy + ty - cy));
  const r = (v) => Math.round(v * 10000) / 10000;
  return {
    frames: s.length,
    scaleMin: r(Math.min(...s)), scaleMax: r(Math.max(...s)),
    degMin: r(Math.min(...deg)), degMax: r(Math.max(...deg)),
    shiftMax: r(Math.max(...shift)),
  };
}

/**
 * An opening curve with the head's scale taken out: `ratio[f] / scale[f]`. A step towards the
 * camera enlarges the inner-lip gap and the eye distance alike, so this is what the mouth itself
 * did (issue 4: "a step towards the camera must not read as the mouth opening").
 */
export function headFree(ratio, scale) {
  return ratio.map((v, f) => (Number.isFinite(scale[f]) && scale[f] > 0 ? v / scale[f] : NaN));
}

/**
 * Box around the photo's mouth and chin: the bounding box of its named points, grown by 0.6 of
 * the mouth width left, right and down (the chin drops) and 0.5 up — the box the page's own
 * export test uses (tests/ui-path.test.mjs) — clipped to the image.
 */
export function mouthBox(points, width, height) {
  const xs = Object.values(points).map((p) => p[0]);
  const ys = Object.values(points).map((p) => p[1]);
  const mw = points['8.3'][0] - points['8.4'][0];
  return {
    x0: Math.max(0, Math.floor(Math.min(...xs) - 0.6 * mw)),
    x1: Math.min(width, Math.ceil(Math.max(...xs) + 0.6 * mw)),
    y0: Math.max(0, Math.floor(Math.min(...ys) - 0.5 * mw)),
    y1: Math.min(height, Math.ceil(Math.max(...ys) + 0.6 * mw)),
  };
}

/** PSNR (dB) over R, G, B of two RGBA buffers of `width`×`height`, leaving out `box` (x0 ≤ x < x1, y0 ≤ y < y1). */
export function psnrOutside(a, b, width, height, box) {
  let se = 0;
  let n = 0;
  for (let y = 0; y < height; y++) {
    const inRows = box && y >= box.y0 && y < box.y1;
    for (let x = 0; x < width; x++) {
      if (inRows && x >= box.x0 && x < box.x1) continue;
      const i = (y * width + x) * 4;
      const d0 = a[i] - b[i];
      const d1 = a[i + 1] - b[i + 1];
      const d2 = a[i + 2] - b[i + 2];
      se += d0 * d0 + d1 * d1 + d2 * d2;
      n += 3;
    }
  }
  if (!n) return NaN;
  return se === 0 ? Infinity : 10 * Math.log10((255 * 255 * n) / se);
}

export function round(v, digits = 2) {
  if (!Number.isFinite(v)) return null;
  const k = 10 ** digits;
  return Math.round(v * k) / k;
}
