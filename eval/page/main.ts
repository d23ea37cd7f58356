// Harness page of `npm run eval` (scripts/eval.mjs): measures frames with the page's own
// detector, web/src/detect (MediaPipe Face Mesh → the 26 thesis points), exactly as the page
// places points. Frames come from Node as raw RGBA (decoded there by ffmpeg, one at a time),
// pulled from the harness server's `/next` (eval/harness.mjs): 204 means the sequence ended.
import { detectMouthPoints, initDetector, POINT_NAMES } from '../../web/src/detect/index';

let scaled: HTMLCanvasElement | null = null;
let plain: HTMLCanvasElement | null = null;
let fetches = 0;

/** Face Mesh landmarks that do not move when speaking: nose tip, outer eye corners. */
const ANCHOR_IDS = [1, 33, 263];

type Result =
  | { found: false; ms: number }
  | { found: true; ms: number; score: number; points: number[]; anchors: number[]; box: number[] };

async function detectImage(img: ImageData, track: boolean, maxSide: number): Promise<Result> {
  const { width: w, height: h } = img;
  const k = Math.min(1, maxSide / Math.max(w, h));
  let src: ImageData | HTMLCanvasElement = img;
  if (k < 1) {
    // Scaled to a size that stays the same along a sequence, so that tracking holds.
    plain ??= document.createElement('canvas');
    plain.width = w;
    plain.height = h;
    plain.getContext('2d')!.putImageData(img, 0, 0);
    scaled ??= document.createElement('canvas');
    scaled.width = Math.round(w * k);
    scaled.height = Math.round(h * k);
    const ctx = scaled.getContext('2d')!;
    ctx.imageSmoothingEnabled = true;
    ctx.imageSmoothingQuality = 'high';
    ctx.drawImage(plain, 0, 0, scaled.width, scaled.height);
    src = scaled;
  }
  const sx = w / src.width;
  const sy = h / src.height;
  const t0 = performance.now();
  const r = await detectMouthPoints(src, { track });
  const ms = performance.now() - t0;
  if (!r) return { found: false, ms };
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (let i = 0; i < r.landmarks.length; i += 3) {
    x0 = Math.min(x0, r.landmarks[i]);
    x1 = Math.max(x1, r.landmarks[i]);
    y0 = Math.min(y0, r.landmarks[i + 1]);
    y1 = Math.max(y1, r.landmarks[i + 1]);
  }
  const round = (v: number) => Math.round(v * 1000) / 1000;
  const points = Array.from(r.points, (v, i) => round(i % 2 === 0 ? v * sx : v * sy));
  const anchors = ANCHOR_IDS.flatMap((i) => [round(r.landmarks[3 * i] * sx), round(r.landmarks[3 * i + 1] * sy)]);
  return { found: true, ms, score: r.score, points, anchors, box: [x0 * sx, y0 * sy, x1 * sx, y1 * sy] };
}

const api = {
  names: POINT_NAMES,
  async init(): Promise<number> {
    const t0 = performance.now();
    await initDetector();
    return performance.now() - t0;
  },
  /**
   * Detects the face in up to `count` frames pulled from `/next` (each `w`×`h` RGBA). `track`:
   * the first frame follows the previous call's last frame of the same sequence; every later
   * frame follows the one before (Face Mesh tracks the face: one run). An untracked frame is
   * searched anew and its landmarks settle. Frames larger than `maxSide` are scaled down first.
   * Points, anchors and the landmarks' box are in the frame's pixels.
   */
  async detectMany(w: number, h: number, count: number, track: boolean, maxSide = 640) {
    const results: Result[] = [];
    for (let k = 0; k < count; k++) {
      const res = await fetch(`/next?n=${fetches++}`, { cache: 'no-store' });
      if (res.status === 204) return { results, ended: true };
      if (!res.ok) throw new Error(`/next: HTTP ${res.status}`);
      const px = new Uint8ClampedArray(await res.arrayBuffer());
      if (px.length !== w * h * 4) throw new Error(`frame has ${px.length} bytes, expected ${w * h * 4}`);
      results.push(await detectImage(new ImageData(px, w, h), track || k > 0, maxSide));
    }
    return { results, ended: false };
  },
};

(window as unknown as { evalPage: typeof api }).evalPage = api;
document.getElementById('status')!.textContent = 'ready';
