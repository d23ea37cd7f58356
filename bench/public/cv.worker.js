// OpenCV.js (@techstark/opencv-js, from node_modules, served by the bench server as
// /opencv.js) in a classic worker: the same work as talkface's, on the same windows.
// Messages: { id, cmd, args } → { id, result } | { id, error }.
/* global cv, importScripts */
importScripts('/opencv.js');

const ready = new Promise((resolve) => {
  const c = self.cv;
  if (c && c.Mat) resolve();
  else if (c && typeof c.then === 'function' && !c.onRuntimeInitialized) {
    // Some builds hand out a promise of the module.
    c.then((m) => {
      self.cv = m;
      resolve();
    });
  } else c.onRuntimeInitialized = () => resolve();
});

let S = null;

function grey(rgba, w, h) {
  const m = new cv.Mat(h, w, cv.CV_8UC1);
  const d = m.data;
  for (let j = 0, n = w * h; j < n; j++) d[j] = rgba[4 * j + 1];
  return m;
}

/** Identity plus a small smooth displacement: a warp that samples every pixel bilinearly. */
function maps(w, h, x0, y0) {
  const mx = new cv.Mat(h, w, cv.CV_32FC1);
  const my = new cv.Mat(h, w, cv.CV_32FC1);
  const dx = mx.data32F;
  const dy = my.data32F;
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      dx[y * w + x] = x0 + x + 1.7 * Math.sin(y / 9);
      dy[y * w + x] = y0 + y + 1.3 * Math.cos(x / 11);
    }
  }
  return { mx, my };
}

function freeState() {
  if (!S) return;
  for (const g of S.greens) g.delete();
  S.res.delete();
  S.src.delete();
  for (const r of Object.values(S.remaps)) {
    r.mx.delete();
    r.my.delete();
    r.dst.delete();
  }
  S = null;
}

/** The template and search rectangles of point k of a pair, clipped to the image (null if empty). */
function rects(ax, ay, win, w, h) {
  const [s0, s1, t0, t1, dx0, dx1, dy0, dy1] = win;
  const tx0 = Math.max(0, ax - s0);
  const ty0 = Math.max(0, ay - t0);
  const tx1 = Math.min(w - 1, ax + s1);
  const ty1 = Math.min(h - 1, ay + t1);
  if (tx0 > tx1 || ty0 > ty1) return null;
  const tw = tx1 - tx0 + 1;
  const th = ty1 - ty0 + 1;
  const wx0 = Math.max(0, tx0 + dx0);
  const wy0 = Math.max(0, ty0 + dy0);
  const wx1 = Math.min(w, tx0 + dx1 + tw);
  const wy1 = Math.min(h, ty0 + dy1 + th);
  if (wx1 - wx0 < tw || wy1 - wy0 < th) return null;
  return { tpl: new cv.Rect(tx0, ty0, tw, th), win: new cv.Rect(wx0, wy0, wx1 - wx0, wy1 - wy0), ox: wx0 - tx0, oy: wy0 - ty0 };
}

const cmds = {
  async init() {
    await ready;
    const info = cv.getBuildInformation ? cv.getBuildInformation() : '';
    const version = (/General configuration for OpenCV ([^\s=]+)/.exec(info) || [])[1] || 'unknown';
    return { version, simd: /SIMD[^\n]*YES|CPU_BASELINE:[^\n]*SIMD/i.test(info), threads: /Threads[^\n]*YES|pthreads/i.test(info) };
  },

  prepare({ frames, width, height, anchors, photo, mouth }) {
    freeState();
    const greens = frames.map((f) => grey(f, width, height));
    const src = new cv.Mat(height, width, cv.CV_8UC4);
    const [x0, y0, x1, y1] = mouth;
    const remaps = {
      mouth: { ...maps(x1 - x0, y1 - y0, x0, y0), dst: new cv.Mat(y1 - y0, x1 - x0, cv.CV_8UC4) },
      full: { ...maps(photo.width, photo.height, 0, 0), dst: new cv.Mat(photo.height, photo.width, cv.CV_8UC4) },
    };
    S = { frames, width, height, anchors, greens, src, remaps, res: new cv.Mat(), windows: null };
    return true;
  },

  setWindows({ windows }) {
    S.windows = Array.from({ length: windows.length / 8 }, (_, k) => Array.from(windows.subarray(8 * k, 8 * k + 8)));
    return true;
  },

  /** Best integer offset (dx, dy) and γ of every point of every pair (untimed). */
  nccResults() {
    const { frames, anchors, greens, res, windows, width: w, height: h } = S;
    const n = frames.length - 1;
    const out = new Float32Array(n * 26 * 3).fill(NaN);
    for (let i = 0; i < n; i++) {
      for (let k = 0; k < 26; k++) {
        const r = rects(anchors[i * 52 + 2 * k], anchors[i * 52 + 2 * k + 1], windows[k], w, h);
        if (!r) continue;
        const tpl = greens[i].roi(r.tpl);
        const win = greens[i + 1].roi(r.win);
        cv.matchTemplate(win, tpl, res, cv.TM_CCOEFF_NORMED);
        const m = cv.minMaxLoc(res);
        out[i * 78 + 3 * k] = m.maxLoc.x + r.ox;
        out[i * 78 + 3 * k + 1] = m.maxLoc.y + r.oy;
        out[i * 78 + 3 * k + 2] = m.maxVal;
        tpl.delete();
        win.delete();
      }
    }
    return out;
  },

  /**
   * One round: matchTemplate(TM_CCOEFF_NORMED) + minMaxLoc for the 26 points of every pair,
   * the template and search windows as ROIs of the green planes; ms per frame.
   */
  nccRound() {
    const { frames, anchors, greens, res, windows, width: w, height: h } = S;
    const n = frames.length - 1;
    let acc = 0;
    const t0 = performance.now();
    for (let i = 0; i < n; i++) {
      const prev = greens[i];
      const cur = greens[i + 1];
      for (let k = 0; k < 26; k++) {
        const r = rects(anchors[i * 52 + 2 * k], anchors[i * 52 + 2 * k + 1], windows[k], w, h);
        if (!r) continue;
        const tpl = prev.roi(r.tpl);
        const win = cur.roi(r.win);
        cv.matchTemplate(win, tpl, res, cv.TM_CCOEFF_NORMED);
        acc += cv.minMaxLoc(res).maxLoc.x;
        tpl.delete();
        win.delete();
      }
    }
    const ms = (performance.now() - t0) / n;
    return acc >= 0 ? ms : NaN;
  },

  /** One round: copy the frame in, remap (bilinear) of the mouth window or the full photo size; ms per frame. */
  remapRound({ which }) {
    const { frames, src } = S;
    const r = S.remaps[which];
    let acc = 0;
    const t0 = performance.now();
    for (let i = 1; i < frames.length; i++) {
      src.data.set(frames[i]);
      cv.remap(src, r.dst, r.mx, r.my, cv.INTER_LINEAR, cv.BORDER_REPLICATE, new cv.Scalar());
      acc += r.dst.data[0];
    }
    const ms = (performance.now() - t0) / (frames.length - 1);
    return acc >= 0 ? ms : NaN;
  },

  memory() {
    return cv.HEAPU8 ? cv.HEAPU8.byteLength : (self.wasmMemory ? self.wasmMemory.buffer.byteLength : 0);
  },
};

self.onmessage = async (e) => {
  const { id, cmd, args } = e.data;
  try {
    await ready;
    self.postMessage({ id, result: await cmds[cmd](args || {}) });
  } catch (err) {
    self.postMessage({ id, error: String((err && err.message) || err) });
  }
};
