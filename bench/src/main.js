// The bench page: decodes the first frames of a clip, tracks them with talkface, then times
// talkface (plain and SIMD builds, each in its worker) and OpenCV.js (its own worker) on the
// same work, one engine after the other, round by round. bench/run.mjs drives it through
// `window.bench` and makes the table.
import { BlobSource, Input, MP4, VideoSampleSink, WEBM } from 'mediabunny';

/** A tiny module using one SIMD instruction (i32x4.splat): valid only where wasm SIMD runs. */
const SIMD_PROBE = new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 8, 1, 6, 0, 65, 0, 253, 17, 11,
]);
const simd = WebAssembly.validate(SIMD_PROBE);

class Rpc {
  constructor(worker) {
    this.w = worker;
    this.next = 1;
    this.pending = new Map();
    worker.onmessage = (e) => {
      const p = this.pending.get(e.data.id);
      if (!p) return;
      this.pending.delete(e.data.id);
      if ('error' in e.data) p.reject(new Error(e.data.error));
      else p.resolve(e.data.result);
    };
    worker.onerror = (e) => {
      for (const p of this.pending.values()) p.reject(new Error(`worker failed: ${e.message || e.type}`));
      this.pending.clear();
    };
  }
  call(cmd, args) {
    const id = this.next++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.w.postMessage({ id, cmd, args });
    });
  }
}

const tfWorker = () => new Rpc(new Worker(new URL('./tf.worker.js', import.meta.url), { type: 'module' }));

async function decodeFrames(url, count) {
  const blob = await (await fetch(url)).blob();
  const input = new Input({ formats: [MP4, WEBM], source: new BlobSource(blob) });
  const track = await input.getPrimaryVideoTrack();
  const width = await track.getDisplayWidth();
  const height = await track.getDisplayHeight();
  const canvas = new OffscreenCanvas(width, height);
  const ctx = canvas.getContext('2d', { willReadFrequently: true });
  const frames = [];
  for await (const s of new VideoSampleSink(track).samples()) {
    try {
      s.drawWithFit(ctx, { fit: 'fill' });
      frames.push(new Uint8Array(ctx.getImageData(0, 0, width, height).data.buffer));
    } finally {
      s.close();
    }
    if (frames.length >= count) break;
  }
  input.dispose();
  return { frames, width, height };
}

async function loadPhoto(url) {
  const bmp = await createImageBitmap(await (await fetch(url)).blob());
  const c = new OffscreenCanvas(bmp.width, bmp.height);
  const ctx = c.getContext('2d', { willReadFrequently: true });
  ctx.drawImage(bmp, 0, 0);
  return { rgba: new Uint8Array(ctx.getImageData(0, 0, bmp.width, bmp.height).data.buffer), width: bmp.width, height: bmp.height };
}

const THESIS = new Int32Array(26 * 8);
for (let k = 0; k < 26; k++) THESIS.set([17, 17, 17, 17, -3, 3, -3, 3], 8 * k); // 35² content in a 41² search window

let E = null; // engines and prepared data

/** How many points of talkface's matches land on OpenCV's best offset (integer matching only). */
function agreement(a, b) {
  let same = 0;
  let n = 0;
  for (let i = 0; i < a.length; i += 3) {
    if (!Number.isFinite(b[i]) || a[i + 2] < -1) continue;
    n++;
    if (Math.round(a[i]) === b[i] && Math.round(a[i + 1]) === b[i + 1]) same++;
  }
  return n ? same / n : NaN;
}

async function setup({ clip, photo, frames: count, refPoints, photoPoints }) {
  const t0 = performance.now();
  const engines = { plain: tfWorker(), cv: new Rpc(new Worker('/cv.worker.js')) };
  if (simd) engines.simd = tfWorker();
  const [, , cvInfo] = await Promise.all([
    engines.plain.call('init', { variant: 'plain' }),
    engines.simd ? engines.simd.call('init', { variant: 'simd' }) : null,
    engines.cv.call('init'),
  ]);
  const v = await decodeFrames(`/media/${clip}`, count);
  const ph = await loadPhoto(`/media/${photo}`);
  const tf = engines.plain;
  const ref = await tf.call('fill', refPoints);
  ph.points = await tf.call('fill', photoPoints);
  const points = await tf.call('track', { frames: v.frames, width: v.width, height: v.height, refPoints: ref });
  const anchors = new Int32Array(points.length);
  for (let j = 0; j < points.length; j++) anchors[j] = Math.round(points[j]);
  const robust = await tf.call('robustWindows', { points: ref });
  const mouth = await tf.call('composeWindow', { photo: ph, points: ph.points, firstPoints: ref });
  const data = { frames: v.frames, width: v.width, height: v.height, anchors, points, refPoints: ref, photo: ph, mouth: Array.from(mouth) };
  const tfs = ['plain', 'simd'].filter((k) => engines[k]);
  await Promise.all([...tfs.map((k) => engines[k].call('prepare', data)), engines.cv.call('prepare', data)]);
  // Agreement of the best offsets on both window sets (integer offsets, as OpenCV gives).
  const agree = {};
  for (const [name, win] of [['thesis', THESIS], ['robust', robust]]) {
    await Promise.all(Object.values(engines).map((e) => e.call('setWindows', { windows: win })));
    const [a, b] = await Promise.all([tf.call('nccResults', { subpixel: false }), engines.cv.call('nccResults')]);
    agree[name] = agreement(a, b);
  }
  E = { engines, tfs, windows: { thesis: THESIS, robust }, current: 'robust' };
  const memory = {};
  for (const k of tfs) memory[k] = await engines[k].call('memory');
  return {
    simd, crossOriginIsolated: self.crossOriginIsolated, opencv: cvInfo, width: v.width, height: v.height,
    frames: v.frames.length, photo: { width: ph.width, height: ph.height }, mouth: data.mouth,
    robustWindows: Array.from(robust), agreement: agree, wasmMemory: memory, setupSeconds: (performance.now() - t0) / 1000,
  };
}

async function useWindows(name) {
  if (E.current === name) return;
  await Promise.all(Object.values(E.engines).map((e) => e.call('setWindows', { windows: E.windows[name] })));
  E.current = name;
}

/**
 * One round of one test; `order` rotates which engine goes first. Returns ms per frame by engine.
 *   ncc-thesis, ncc-robust: talkface NccBench.run vs OpenCV matchTemplate + minMaxLoc
 *   track: talkface Tracker (no OpenCV counterpart)
 *   compose: talkface Compositor vs OpenCV remap of the mouth window and of the full photo size
 */
async function round({ test, order = 0 }) {
  const out = {};
  const tfs = E.tfs;
  let jobs;
  if (test === 'ncc-thesis' || test === 'ncc-robust') {
    await useWindows(test.slice(4));
    const subpixel = test === 'ncc-robust'; // the tracker refines its peaks; the thesis does not
    jobs = [...tfs.map((k) => [k, () => E.engines[k].call('nccRound', { subpixel })]), ['opencv', () => E.engines.cv.call('nccRound')]];
  } else if (test === 'track') {
    jobs = tfs.map((k) => [k, () => E.engines[k].call('trackRound')]);
  } else if (test === 'compose') {
    jobs = [
      ...tfs.map((k) => [k, () => E.engines[k].call('composeRound')]),
      ['opencv-remap-mouth', () => E.engines.cv.call('remapRound', { which: 'mouth' })],
      ['opencv-remap-full', () => E.engines.cv.call('remapRound', { which: 'full' })],
    ];
  } else throw new Error(`unknown test ${test}`);
  const k = order % jobs.length;
  for (const [name, run] of [...jobs.slice(k), ...jobs.slice(0, k)]) out[name] = await run();
  return out;
}

function transcode(args) {
  const w = new Worker(new URL('./transcode.worker.js', import.meta.url), { type: 'module' });
  const rpc = new Rpc(w);
  return rpc.call('transcode', args).finally(() => w.terminate());
}

async function memory() {
  const out = {};
  for (const k of E.tfs) out[k] = await E.engines[k].call('memory');
  return out;
}

window.bench = { setup, round, transcode, memory, simd };
document.getElementById('status').textContent = 'ready';
