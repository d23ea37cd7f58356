// Test page for web/src/detect: exposes window.detectTest for tests/detect-accuracy.test.mjs.
import {
  detectMouthPoints, initDetector, disposeDetector, mapLandmarks, POINT_NAMES,
  OUTER_UPPER, OUTER_LOWER, INNER_UPPER, INNER_LOWER,
} from '../../web/src/detect/index';

type Kind = 'bitmap' | 'canvas' | 'offscreen' | 'imagedata';

async function load(url: string, kind: Kind): Promise<ImageBitmap | HTMLCanvasElement | OffscreenCanvas | ImageData> {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  const bmp = await createImageBitmap(await res.blob());
  if (kind === 'bitmap') return bmp;
  if (kind === 'offscreen') {
    const oc = new OffscreenCanvas(bmp.width, bmp.height);
    oc.getContext('2d')!.drawImage(bmp, 0, 0);
    return oc;
  }
  const c = document.createElement('canvas');
  c.width = bmp.width;
  c.height = bmp.height;
  const ctx = c.getContext('2d')!;
  ctx.drawImage(bmp, 0, 0);
  if (kind === 'canvas') return c;
  return ctx.getImageData(0, 0, c.width, c.height);
}

const api = {
  names: POINT_NAMES,
  module: {
    detectMouthPoints, initDetector, mapLandmarks,
    contours: { OUTER_UPPER, OUTER_LOWER, INNER_UPPER, INNER_LOWER },
  },
  async init(maxRuns?: number): Promise<number> {
    const t0 = performance.now();
    await initDetector({ maxRuns });
    return performance.now() - t0;
  },
  async dispose(): Promise<void> {
    await disposeDetector();
  },
  async detect(url: string, kind: Kind = 'bitmap') {
    const src = await load(url, kind);
    const t0 = performance.now();
    const r = await detectMouthPoints(src);
    const ms = performance.now() - t0;
    if (!r) return { found: false, ms, width: src.width, height: src.height };
    return {
      found: true,
      ms,
      width: src.width,
      height: src.height,
      points: Array.from(r.points),
      landmarks: Array.from(r.landmarks),
      score: r.score,
    };
  },
};

(window as unknown as { detectTest: typeof api }).detectTest = api;
document.getElementById('status')!.textContent = 'ready';
