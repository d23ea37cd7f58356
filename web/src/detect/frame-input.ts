/**
 * The detector's input (detect/frame-detector.ts): RGBA pixels as an RGB float
 * tensor, scaled down by a box filter when the frame is larger than the detector
 * needs, and, on a tracked frame, only the region around the face followed.
 *
 * Face Mesh on a tracked frame looks only inside the face region it took from the
 * frame before (face-landmarks-detection keeps it normalized to the image), so
 * the tensor needs to hold only that region's bounding box: the region is
 * re-expressed in the crop's coordinates for the call and back afterwards, the
 * landmarks come back shifted by the crop's corner. The pixels the landmark
 * model samples are the same; the conversion shrinks with the crop (a
 * 720×1280 frame whose face fills a third of it converts a quarter of its pixels).
 */
import * as tf from '@tensorflow/tfjs-core';

/** A face region as face-landmarks-detection keeps it: normalized to the image, rotation in radians. */
export interface NormRect {
  xCenter: number;
  yCenter: number;
  width: number;
  height: number;
  rotation?: number;
}

/** A pixel region [x0, x1) × [y0, y1) of the (scaled) image. */
export interface Region {
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

/** Pixels around the region the sampling may reach (bilinear neighbours, rounding). */
const MARGIN = 3;

/** The bounding box of `r` (rotated) in a `w` × `h` image, with a margin, clamped to the image. */
export function regionAround(r: NormRect, w: number, h: number): Region | null {
  const rot = r.rotation ?? 0;
  const rw = r.width * w;
  const rh = r.height * h;
  const ex = (Math.abs(rw * Math.cos(rot)) + Math.abs(rh * Math.sin(rot))) / 2 + MARGIN;
  const ey = (Math.abs(rw * Math.sin(rot)) + Math.abs(rh * Math.cos(rot))) / 2 + MARGIN;
  const cx = r.xCenter * w;
  const cy = r.yCenter * h;
  const reg = {
    x0: Math.max(0, Math.floor(cx - ex)),
    y0: Math.max(0, Math.floor(cy - ey)),
    x1: Math.min(w, Math.ceil(cx + ex)),
    y1: Math.min(h, Math.ceil(cy + ey)),
  };
  if (!(reg.x1 - reg.x0 >= 8 && reg.y1 - reg.y0 >= 8)) return null;
  return reg;
}

/** `r` (normalized to the `w` × `h` image) normalized to `reg` instead; `back`: the other way. */
export function toRegion(r: NormRect, reg: Region, w: number, h: number, back = false): NormRect {
  const cw = reg.x1 - reg.x0;
  const ch = reg.y1 - reg.y0;
  if (back) {
    return {
      ...r,
      xCenter: (r.xCenter * cw + reg.x0) / w,
      yCenter: (r.yCenter * ch + reg.y0) / h,
      width: (r.width * cw) / w,
      height: (r.height * ch) / h,
    };
  }
  return {
    ...r,
    xCenter: (r.xCenter * w - reg.x0) / cw,
    yCenter: (r.yCenter * h - reg.y0) / ch,
    width: (r.width * w) / cw,
    height: (r.height * h) / ch,
  };
}

/**
 * The RGB of `rgba` (`w` × `h`) scaled by `k` ≤ 1 (each output pixel the mean of the source
 * pixels whose centres fall in it), the part `reg` of the scaled image (all of it by default),
 * as an [rows, columns, 3] float tensor.
 */
export function rgbTensor(rgba: ArrayLike<number>, w: number, h: number, k: number, reg?: Region): tf.Tensor3D {
  const ow = Math.max(1, Math.round(w * k));
  const oh = Math.max(1, Math.round(h * k));
  const { x0: X0, y0: Y0, x1: X1, y1: Y1 } = reg ?? { x0: 0, y0: 0, x1: ow, y1: oh };
  const cw = X1 - X0;
  const ch = Y1 - Y0;
  const out = new Float32Array(cw * ch * 3);
  if (ow === w && oh === h) {
    for (let y = Y0, j = 0; y < Y1; y++) {
      for (let i = (y * w + X0) * 4, e = (y * w + X1) * 4; i < e; i += 4, j += 3) {
        out[j] = rgba[i];
        out[j + 1] = rgba[i + 1];
        out[j + 2] = rgba[i + 2];
      }
    }
    return tf.tensor3d(out, [ch, cw, 3], 'float32');
  }
  const sx = w / ow;
  const sy = h / oh;
  const xs = new Int32Array(cw + 1);
  for (let x = X0; x <= X1; x++) xs[x - X0] = Math.min(w, Math.floor(x * sx));
  for (let y = Y0, j = 0; y < Y1; y++) {
    const y0 = Math.floor(y * sy);
    const y1 = Math.max(y0 + 1, Math.min(h, Math.floor((y + 1) * sy)));
    for (let x = 0; x < cw; x++, j += 3) {
      const x0 = xs[x];
      const x1 = Math.max(x0 + 1, xs[x + 1]);
      let r = 0,
        g = 0,
        b = 0;
      for (let yy = y0; yy < y1; yy++) {
        for (let i = (yy * w + x0) * 4, e = (yy * w + x1) * 4; i < e; i += 4) {
          r += rgba[i];
          g += rgba[i + 1];
          b += rgba[i + 2];
        }
      }
      const c = 1 / ((y1 - y0) * (x1 - x0));
      out[j] = r * c;
      out[j + 1] = g * c;
      out[j + 2] = b * c;
    }
  }
  return tf.tensor3d(out, [ch, cw, 3], 'float32');
}
