// talkface engine in a worker (as the page runs it): one worker per build, plain or SIMD, so
// both can be loaded side by side. Timed loops only call the engine; everything they need is
// prepared beforehand. Messages: { id, cmd, args } → { id, result } | { id, error }.
// The bench's build of the engine: the page's, plus the bench exports (NccBench, robustWindows,
// composeWindow) of the cargo feature `bench` (`bash scripts/build-wasm.sh --bench`).
import init, * as tf from '../../.cache/wasm-pkg-bench/talkface.js';

const WASM = {
  plain: new URL('../../.cache/wasm-pkg-bench/talkface_bg.wasm', import.meta.url),
  simd: new URL('../../.cache/wasm-pkg-bench/talkface_simd_bg.wasm', import.meta.url),
};
const EDGE = 100; // the page's defaults (web/index.html: t = 100, H_edge = 2)
const H_EDGE = 2;

let exp = null; // wasm exports (memory)
let S = null; // prepared state

const cmds = {
  async init({ variant }) {
    exp = await init({ module_or_path: WASM[variant] });
    return { variant, memory: exp.memory.buffer.byteLength };
  },

  /** Completes named points (e.g. the 9 of a reference file) to the 26 of the model. */
  fill({ names, xy }) {
    return tf.fillPoints(names, new Float32Array(xy));
  },

  robustWindows({ points }) {
    return tf.robustWindows(points);
  },

  composeWindow({ photo, points, firstPoints }) {
    return tf.composeWindow(photo.rgba, photo.width, photo.height, points, firstPoints);
  },

  /** Tracks the frames from frame 0 (Robust mode, as the page): points per frame, n × 52. */
  track({ frames, width, height, refPoints }) {
    const t = new tf.Tracker(frames[0], width, height, refPoints, 'robust', EDGE);
    const out = new Float32Array(frames.length * 52);
    out.set(refPoints, 0);
    for (let i = 1; i < frames.length; i++) {
      t.inputView().set(frames[i]);
      out.set(t.trackInput().points, i * 52);
    }
    t.free();
    return out;
  },

  /**
   * Keeps the frames, builds the NCC bench (green planes in wasm memory, anchors per frame)
   * and remembers the photo for the compositor.
   */
  prepare({ frames, width, height, anchors, points, refPoints, photo }) {
    S?.ncc?.free();
    const ncc = new tf.NccBench(width, height);
    frames.forEach((f, i) => ncc.addFrame(f, anchors.subarray(i * 52, i * 52 + 52)));
    S = { frames, width, height, points, refPoints, photo, ncc, windows: null };
    return { memory: exp.memory.buffer.byteLength };
  },

  setWindows({ windows }) {
    S.ncc.setWindows(windows);
    S.windows = windows;
    return true;
  },

  /** dx, dy, γ of every point of every frame pair (untimed; for the agreement check). */
  nccResults({ subpixel }) {
    const n = S.frames.length - 1;
    const out = new Float32Array(n * 26 * 3);
    for (let i = 0; i < n; i++) {
      S.ncc.run(i, subpixel);
      out.set(S.ncc.results(), i * 78);
    }
    return out;
  },

  /** One round: NCC of the 26 points for every frame pair; ms per frame. */
  nccRound({ subpixel }) {
    const n = S.frames.length - 1;
    const ncc = S.ncc;
    const t0 = performance.now();
    for (let i = 0; i < n; i++) ncc.run(i, subpixel);
    return (performance.now() - t0) / n;
  },

  /** One round: the whole Tracker (Robust) per frame, frame copied in; ms per frame. */
  trackRound() {
    const { frames, width, height, refPoints } = S;
    const t = new tf.Tracker(frames[0], width, height, refPoints, 'robust', EDGE);
    const t0 = performance.now();
    for (let i = 1; i < frames.length; i++) {
      t.inputView().set(frames[i]);
      t.trackInput().points; // the page reads them
    }
    const ms = (performance.now() - t0) / (frames.length - 1);
    t.free();
    return ms;
  },

  /**
   * One round: one frame's whole compositing as the page does it (the frame rows the compositor
   * reads copied into wasm memory, composeInput, output view); ms per frame.
   */
  composeRound() {
    const { frames, width, height, points, refPoints, photo } = S;
    const c = new tf.Compositor(photo.rgba, photo.width, photo.height, photo.points, refPoints, EDGE, H_EDGE);
    let sum = 0;
    const t0 = performance.now();
    for (let i = 1; i < frames.length; i++) {
      const fp = points.subarray(i * 52, i * 52 + 52);
      // Only the frame rows the compositor reads (the inner mouth) are copied in.
      const [y0, y1] = c.inputRows(height, fp);
      c.inputView(width, height).set(frames[i].subarray(y0 * width * 4, y1 * width * 4), y0 * width * 4);
      c.composeInput(width, height, fp);
      sum += c.outputView()[0];
    }
    const ms = (performance.now() - t0) / (frames.length - 1);
    c.free();
    return sum >= 0 ? ms : NaN;
  },

  memory() {
    return exp.memory.buffer.byteLength;
  },
};

self.onmessage = async (e) => {
  const { id, cmd, args } = e.data;
  try {
    self.postMessage({ id, result: await cmds[cmd](args || {}) });
  } catch (err) {
    self.postMessage({ id, error: String((err && err.message) || err) });
  }
};
