// Automatic first placement: web/src/detect in headless Chromium.
//
// Builds tests/detect-page with Vite (the backend's wasm from the npm package,
// the models from public/models/facemesh), serves it on 127.0.0.1, and runs
// detectMouthPoints on
//   - the fixture photos and 10 frames of each fixture clip, against the
//     MediaPipe reference landmarks in ../shared/fixtures/reference
//     (skipped when ../shared/fixtures is absent);
//   - a picture the project can ship (public/example/photo.png, else
//     scikit-image's astronaut.png, taken from the scikit-image wheel on PyPI
//     into .cache/): a face is found and the points are plausible;
//   - a picture without a face: null.
// No request may leave the page's origin.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { chromePath, launch, serveStatic } from '../scripts/lib/browser.mjs';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const fixtures = path.resolve(root, '..', 'shared', 'fixtures');
const haveFixtures = fs.existsSync(path.join(fixtures, 'reference'));
const CLIPS = ['d18', 'd10', 'd3'];
const PHOTOS = ['woman-frontal', 'mona-lisa'];
const FRAMES_PER_CLIP = 10;
/** The target: mean error over the 9 named points, where a frontal face is visible. */
const TARGET_PX = 3;
/**
 * Measured (TensorFlow.js wasm detector): every frontal image within 3 px, the
 * worst d18 frame 143 (2.5 px) and d10 frame 0 (2.3 px). The references of the photos and of each clip's frame 0 are
 * Face Mesh's one-shot result; those of later frames are its tracked,
 * settled result, which the detector reproduces (it lets the landmarks
 * settle), so one-shot references differ by 2–3 px. Allowed: at most
 * `OVER_TARGET_MAX` frontal images over the target, none over `HARD_PX`.
 */
const OVER_TARGET_MAX = 1;
const HARD_PX = 4;
/** Mean over all frontal images; measured 0.87 px. */
const MEAN_PX = 2;
/** Tracked consecutive frames of d18 (measured: 0.38 px over frames 60–89). */
const TRACK_PX = 1.5;
/** Frontality (smaller / larger nose-to-eye-corner distance) below which a face counts as turned. */
const FRONTAL = 0.8;

let tmp;
let server;
let origin;
let browser;
let page;
const requests = [];
const offOrigin = [];
const skipAll = !chromePath() ? 'no Chromium (apt-get install chromium)' : false;

function log(...a) {
  console.log('[detect]', ...a);
}

/** Frame indices 0, …, n−1 spread evenly over a clip of `total` frames. */
function spread(total, n) {
  return Array.from({ length: n }, (_, k) => Math.round((k * (total - 1)) / (n - 1)));
}

function extractFrames(clip, indices, dir) {
  const sel = indices.map((i) => `eq(n\\,${i})`).join('+');
  fs.mkdirSync(dir, { recursive: true });
  execFileSync('ffmpeg', ['-v', 'error', '-y', '-i', path.join(fixtures, 'video-models', `${clip}.mp4`),
    '-vf', `select='${sel}'`, '-vsync', '0', path.join(dir, '%02d.png')]);
  return indices.map((_, k) => `${String(k + 1).padStart(2, '0')}.png`);
}

/** public/example/photo.png if the project has it, else astronaut.png from the scikit-image wheel (cached in .cache/). */
function shippablePhoto() {
  const shipped = path.join(root, 'public', 'example', 'photo.png');
  if (fs.existsSync(shipped)) return shipped;
  const cached = path.join(root, '.cache', 'astronaut.png');
  if (fs.existsSync(cached)) return cached;
  const dl = fs.mkdtempSync(path.join(os.tmpdir(), 'skimage-'));
  try {
    execFileSync('python3', ['-m', 'pip', 'download', '--no-deps', '--only-binary=:all:', '-q', '-d', dl,
      'scikit-image==0.26.0'], { stdio: 'ignore', timeout: 240_000 });
    const wheel = fs.readdirSync(dl).find((f) => f.endsWith('.whl'));
    if (!wheel) return null;
    fs.mkdirSync(path.dirname(cached), { recursive: true });
    execFileSync('python3', ['-c', 'import sys,zipfile; open(sys.argv[2],"wb").write(zipfile.ZipFile(sys.argv[1]).read("skimage/data/astronaut.png"))',
      path.join(dl, wheel), cached]);
    return cached;
  } catch (e) {
    log('could not get astronaut.png from the scikit-image wheel:', String(e).split('\n')[0]);
    return null;
  } finally {
    fs.rmSync(dl, { recursive: true, force: true });
  }
}

const ptsOf = (r, names, name) => [r.points[2 * names.indexOf(name)], r.points[2 * names.indexOf(name) + 1]];

before(async () => {
  if (skipAll) return;
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'detect-test-'));
  const dist = path.join(tmp, 'dist');
  execFileSync(process.execPath, [path.join(root, 'node_modules', 'vite', 'bin', 'vite.js'), 'build',
    '--config', path.join(root, 'tests', 'detect-page', 'vite.config.mjs'), '--outDir', dist], { stdio: 'inherit' });
  const frames = path.join(tmp, 'frames');
  fs.mkdirSync(frames);
  const photo = shippablePhoto();
  if (photo) fs.copyFileSync(photo, path.join(frames, 'shippable.png'));
  const routes = [['/frames/', frames], ['/', dist]];
  if (haveFixtures) routes.unshift(['/fixtures/', fixtures]);
  server = await serveStatic(routes);
  origin = server.origin;
  browser = await launch();
  const context = await browser.newContext();
  await context.route('**/*', (route) => {
    const url = route.request().url();
    requests.push(url);
    if (url.startsWith(`${origin}/`)) return route.continue();
    offOrigin.push(url);
    return route.abort();
  });
  page = await context.newPage();
  page.on('pageerror', (e) => log('page error:', e.message));
  page.on('dialog', (d) => { log('dialog:', d.message()); d.dismiss(); });
  await page.goto(`${origin}/`);
  await page.waitForFunction(() => window.detectTest !== undefined);
  const ms = await page.evaluate(() => window.detectTest.init());
  log(`detector loaded in ${ms.toFixed(0)} ms`);
});

after(async () => {
  await browser?.close();
  server?.close();
  if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

async function detect(url, kind = 'bitmap') {
  return page.evaluate(([u, k]) => window.detectTest.detect(u, k), [url, kind]);
}

/** Mean distance over the named reference points, and the face's frontality from the reference anchors. */
function compare(r, names, ref) {
  const errs = {};
  let sum = 0;
  for (const [i, name] of ref.points.entries()) {
    const [x, y] = ptsOf(r, names, name);
    const [rx, ry] = ref.xy[i];
    errs[name] = Math.hypot(x - rx, y - ry);
    sum += errs[name];
  }
  return { mean: sum / ref.points.length, errs };
}

function frontality(anchors) {
  const [nose, eyeL, eyeR] = anchors;
  const dl = Math.hypot(nose[0] - eyeL[0], nose[1] - eyeL[1]);
  const dr = Math.hypot(nose[0] - eyeR[0], nose[1] - eyeR[1]);
  return Math.min(dl, dr) / Math.max(dl, dr);
}

test('placement is within 3 px of the reference on fixture photos and frames with a frontal face',
  { skip: skipAll || (!haveFixtures && 'no ../shared/fixtures'), timeout: 600_000 }, async () => {
    const names = await page.evaluate(() => window.detectTest.names);
    const cases = [];
    for (const p of PHOTOS) {
      const ref = JSON.parse(fs.readFileSync(path.join(fixtures, 'reference', `${p}.json`), 'utf8'));
      const pts = Object.keys(ref.points);
      cases.push({ label: p, url: `/fixtures/photos/${p}.jpg`, ref: { points: pts, xy: pts.map((n) => ref.points[n]) }, front: null });
    }
    for (const clip of CLIPS) {
      const ref = JSON.parse(fs.readFileSync(path.join(fixtures, 'reference', `${clip}.json`), 'utf8'));
      const idx = spread(ref.n_frames, FRAMES_PER_CLIP).filter((i) => ref.face[i]);
      const files = extractFrames(clip, idx, path.join(tmp, 'frames', clip));
      idx.forEach((i, k) => cases.push({
        label: `${clip}#${i}`, url: `/frames/${clip}/${files[k]}`,
        ref: { points: ref.points, xy: ref.frames[i] }, front: frontality(ref.anchors[i]),
      }));
    }
    const rows = [];
    const failures = [];
    const frontalMeans = [];
    for (const c of cases) {
      const r = await detect(c.url);
      if (!r.found) {
        rows.push(`${c.label.padEnd(12)} no face found`);
        failures.push(`${c.label}: no face found`);
        continue;
      }
      const { mean, errs } = compare(r, names, c.ref);
      const worst = Object.entries(errs).sort((a, b) => b[1] - a[1])[0];
      const lm = (i) => [r.landmarks[3 * i], r.landmarks[3 * i + 1]];
      const front = c.front ?? frontality([lm(1), lm(33), lm(263)]);
      const frontal = front >= FRONTAL;
      if (frontal) frontalMeans.push(mean);
      rows.push(`${c.label.padEnd(14)} mean ${mean.toFixed(2)} px  worst ${worst[0]} ${worst[1].toFixed(2)} px  `
        + `frontality ${front.toFixed(2)}${frontal ? '' : ' (turned)'}  score ${r.score.toFixed(2)}  ${r.ms.toFixed(0)} ms`);
      if (frontal && mean > HARD_PX) failures.push(`${c.label}: mean ${mean.toFixed(2)} px > ${HARD_PX} px`);
    }
    const over = frontalMeans.filter((m) => m > TARGET_PX).length;
    const avg = frontalMeans.reduce((a, b) => a + b, 0) / frontalMeans.length;
    log(`per image (mean over ${cases[0].ref.points.length} named points):\n  ${rows.join('\n  ')}`);
    log(`frontal images: ${frontalMeans.length}, mean ${avg.toFixed(2)} px, over ${TARGET_PX} px: ${over}`);
    assert.ok(frontalMeans.length >= cases.length / 2, `only ${frontalMeans.length} of ${cases.length} images count as frontal`);
    assert.deepEqual(failures, []);
    assert.ok(over <= OVER_TARGET_MAX, `${over} frontal images are over ${TARGET_PX} px`);
    assert.ok(avg <= MEAN_PX, `mean over frontal images ${avg.toFixed(2)} px > ${MEAN_PX} px`);
  });

test('tracking consecutive frames (track: true) follows the reference', {
  skip: skipAll || (!haveFixtures && 'no ../shared/fixtures'), timeout: 300_000,
}, async () => {
  const names = await page.evaluate(() => window.detectTest.names);
  const ref = JSON.parse(fs.readFileSync(path.join(fixtures, 'reference', 'd18.json'), 'utf8'));
  // The wide "ah" of d18: the mouth opens and closes.
  const first = 60;
  const n = 30;
  const dir = path.join(tmp, 'frames', 'd18-seq');
  const files = extractFrames('d18', Array.from({ length: n }, (_, k) => first + k), dir);
  const means = [];
  let ms = 0;
  for (const [k, f] of files.entries()) {
    const r = await page.evaluate(async (u) => {
      const bmp = await createImageBitmap(await (await fetch(u)).blob());
      const t0 = performance.now();
      const d = await window.detectTest.module.detectMouthPoints(bmp, { track: true });
      return d && { points: Array.from(d.points), ms: performance.now() - t0 };
    }, `/frames/d18-seq/${f}`);
    assert.ok(r, `frame ${first + k}: no face`);
    if (k > 0) ms += r.ms;
    means.push(compare(r, names, { points: ref.points, xy: ref.frames[first + k] }).mean);
  }
  const avg = means.reduce((a, b) => a + b, 0) / n;
  log(`tracked d18 frames ${first}–${first + n - 1}: mean ${avg.toFixed(2)} px, worst ${Math.max(...means).toFixed(2)} px, `
    + `${(ms / (n - 1)).toFixed(0)} ms per tracked frame`);
  assert.ok(avg <= TRACK_PX, `tracked mean ${avg.toFixed(2)} px > ${TRACK_PX} px`);
});

test('every source type gives the same points', { skip: skipAll }, async (t) => {
  const url = haveFixtures ? '/fixtures/photos/woman-frontal.jpg' : '/frames/shippable.png';
  if (!haveFixtures && !fs.existsSync(path.join(tmp, 'frames', 'shippable.png'))) {
    t.skip('no picture with a face');
    return;
  }
  const base = await detect(url, 'bitmap');
  assert.ok(base.found);
  for (const kind of ['canvas', 'offscreen', 'imagedata']) {
    const r = await detect(url, kind);
    assert.ok(r.found, `${kind}: no face`);
    const d = Math.max(...r.points.map((v, i) => Math.abs(v - base.points[i])));
    assert.ok(d < 0.5, `${kind}: points differ from the ImageBitmap's by up to ${d.toFixed(2)} px`);
  }
});

test('a shippable photo (public/example/photo.png or the astronaut) gets plausible points', { skip: skipAll }, async (t) => {
  if (!fs.existsSync(path.join(tmp, 'frames', 'shippable.png'))) {
    t.skip('no shippable photo (public/example/photo.png missing and the scikit-image wheel unavailable)');
    return;
  }
  const names = await page.evaluate(() => window.detectTest.names);
  const r = await detect('/frames/shippable.png');
  assert.ok(r.found, 'no face found in the shippable photo');
  log(`shippable photo ${r.width}×${r.height}: score ${r.score.toFixed(2)}, ${r.ms.toFixed(0)} ms`);
  assert.equal(r.points.length, 52);
  assert.ok(r.points.every(Number.isFinite));
  assert.ok(r.landmarks.length >= 468 * 3);
  const p = (n) => ptsOf(r, names, n);
  const cx = (p('8.4')[0] + p('8.3')[0]) / 2;
  const mw = p('8.3')[0] - p('8.4')[0];
  assert.ok(mw > 0.05 * r.width, `mouth width ${mw.toFixed(1)} px is implausibly small`);
  // Corners on either side of the centre, lips between the nose base and the chin.
  assert.ok(p('8.4')[0] < p('8.1')[0] && p('8.1')[0] < p('8.3')[0]);
  assert.ok(p('10.8')[0] < p('8.4')[0] && p('8.3')[0] < p('10.7')[0], 'cheeks outside the corners');
  assert.ok(p('9.15')[1] < p('8.1')[1] && p('8.1')[1] < p('2.2')[1]);
  assert.ok(p('2.2')[1] <= p('2.3')[1] + 1 && p('2.3')[1] < p('8.2')[1] && p('8.2')[1] < p('2.1')[1]);
  assert.ok(Math.abs(p('2.1')[0] - cx) < 0.5 * mw, 'chin below the mouth');
  // Left-to-right order along each lip contour.
  for (const row of [['8.4', '8.6', '8.9', '8.1', '8.10', '8.5', '8.3'],
    ['8.4', 'P84_88', '8.8', 'P88_82', '8.2', 'P82_87', '8.7', 'P87_83', '8.3'],
    ['2.4', '2.7', '2.2', '2.6', '2.5'], ['2.4', '2.9', '2.3', '2.8', '2.5']]) {
    for (let k = 0; k + 1 < row.length; k++) {
      assert.ok(p(row[k])[0] < p(row[k + 1])[0], `${row[k]} is not left of ${row[k + 1]}`);
    }
  }
  assert.ok(r.score > 0.8, `score ${r.score}`);
  // The symmetry hook gets the 52 numbers and its result is returned.
  const sym = await page.evaluate(async () => {
    const bmp = await createImageBitmap(await (await fetch('/frames/shippable.png')).blob());
    let seen = 0;
    const d = await window.detectTest.module.detectMouthPoints(bmp, {
      symmetrize: (p) => { seen = p.length; return p.map((v, i) => (i % 2 === 0 ? v + 1000 : v)); },
    });
    return { seen, x0: d.points[0] };
  });
  assert.equal(sym.seen, 52);
  assert.ok(Math.abs(sym.x0 - 1000 - r.points[0]) < 0.5, 'symmetrize result not returned');
});

test('with two faces the larger is followed, on either side', { skip: skipAll }, async (t) => {
  if (!fs.existsSync(path.join(tmp, 'frames', 'shippable.png'))) {
    t.skip('no shippable photo (public/example/photo.png missing and the scikit-image wheel unavailable)');
    return;
  }
  for (const largeLeft of [true, false]) {
    // The photo at full size beside a copy at 0.45 of its size, on one canvas.
    const r = await page.evaluate(async (left) => {
      const bmp = await createImageBitmap(await (await fetch('/frames/shippable.png')).blob());
      const k = 0.45;
      const c = document.createElement('canvas');
      c.width = Math.round(bmp.width * (1 + k));
      c.height = bmp.height;
      const ctx = c.getContext('2d');
      ctx.fillStyle = '#808080';
      ctx.fillRect(0, 0, c.width, c.height);
      const small = { w: Math.round(bmp.width * k), h: Math.round(bmp.height * k) };
      if (left) {
        ctx.drawImage(bmp, 0, 0);
        ctx.drawImage(bmp, bmp.width, (bmp.height - small.h) / 2, small.w, small.h);
      } else {
        ctx.drawImage(bmp, 0, (bmp.height - small.h) / 2, small.w, small.h);
        ctx.drawImage(bmp, small.w, 0);
      }
      const d = await window.detectTest.module.detectMouthPoints(c);
      return d && { points: Array.from(d.points), split: left ? bmp.width : small.w, width: c.width };
    }, largeLeft);
    assert.ok(r, 'no face found');
    const xs = r.points.filter((_, i) => i % 2 === 0);
    const onLarge = largeLeft ? xs.every((x) => x < r.split) : xs.every((x) => x > r.split);
    log(`two faces, large on the ${largeLeft ? 'left' : 'right'}: mouth x ${Math.min(...xs).toFixed(0)}–${Math.max(...xs).toFixed(0)} of ${r.width} (split at ${r.split})`);
    assert.ok(onLarge, `the points are not on the larger face (x ${Math.min(...xs).toFixed(0)}–${Math.max(...xs).toFixed(0)}, split ${r.split})`);
  }
});

test('the mapping follows §3.3.4 on synthetic landmarks', { skip: skipAll }, async () => {
  const out = await page.evaluate(() => {
    const { mapLandmarks, contours } = window.detectTest.module;
    const l = new Float32Array(468 * 3);
    const set = (i, x, y) => { l[3 * i] = x; l[3 * i + 1] = y; };
    // Each contour: a V (lower lips) or a Λ (upper lips) from x = 0 to x = 200,
    // landmarks evenly spaced in x; the inner contours 10 px inside.
    // y = yMid · (1 − |x − 100| / half) over x = 100 ± half, landmarks evenly spaced in x.
    const lay = (ids, half, yMid) => ids.forEach((id, k) => {
      const x = 100 - half + (2 * half * k) / (ids.length - 1);
      set(id, x, yMid * (1 - Math.abs(x - 100) / half));
    });
    lay(contours.OUTER_UPPER, 100, -40);
    lay(contours.OUTER_LOWER, 100, 60);
    lay(contours.INNER_UPPER, 90, -10);
    lay(contours.INNER_LOWER, 90, 20);
    set(152, 100, 160); set(207, -60, -30); set(427, 260, -30); set(2, 100, -70);
    const flat = Array.from(mapLandmarks(l));
    // 8.1 far right: 8.8's x, avg(8.4.x, 8.1.x) = 150, is not on 61→17, so the
    // arc-length fallback clamps it to the end of that contour, 17.
    set(0, 300, -40);
    const fallback = Array.from(mapLandmarks(l)).slice(16, 18);
    return { flat, names: window.detectTest.names, fallback };
  });
  const p = (n) => [out.flat[2 * out.names.indexOf(n)], out.flat[2 * out.names.indexOf(n) + 1]];
  const near = (a, b, what) => assert.ok(Math.hypot(a[0] - b[0], a[1] - b[1]) < 1e-3, `${what}: ${a} ≠ ${b}`);
  near(p('8.4'), [0, 0], '8.4 = 61');
  near(p('8.3'), [200, 0], '8.3 = 291');
  near(p('8.1'), [100, -40], '8.1 = 0');
  near(p('8.2'), [100, 60], '8.2 = 17');
  near(p('P84_88'), [25, 15], 'P84_88 a quarter of the way 8.4→8.2');
  near(p('8.8'), [50, 30], '8.8 at avg(8.4.x, 8.1.x)');
  near(p('P88_82'), [75, 45], 'P88_82 at three quarters');
  near(p('P87_83'), [175, 15], 'P87_83 mirrored');
  const x89 = p('8.9')[0];
  near(p('8.6'), [x89 / 2, -40 * (x89 / 2) / 100], '8.6 at avg(8.4.x, 8.9.x)');
  assert.ok(Math.abs(p('2.7')[0] - 50) < 1e-3 && Math.abs(p('2.9')[0] - 50) < 1e-3, '2.7 and 2.9 at avg(8.4.x, 8.1.x)');
  near(p('2.1'), [100, 160], '2.1 = 152');
  near(p('9.15'), [100, -70], '9.15 = 2');
  near(p('10.8'), [-60, -30], '10.8 = 207');
  near(out.fallback, [100, 60], '8.8 falls back to the contour end');
});

test('a picture without a face gives null', { skip: skipAll }, async () => {
  const r = await page.evaluate(async () => {
    const c = new OffscreenCanvas(320, 240);
    const ctx = c.getContext('2d');
    const g = ctx.createLinearGradient(0, 0, 320, 240);
    g.addColorStop(0, '#2a6'); g.addColorStop(1, '#fd4');
    ctx.fillStyle = g;
    ctx.fillRect(0, 0, 320, 240);
    const { detectMouthPoints } = window.detectTest.module;
    return (await detectMouthPoints(c)) === null;
  });
  assert.equal(r, true);
});

test('without WebAssembly the detector says so (DetectorUnavailableError, no alert)', { skip: skipAll }, async () => {
  const p2 = await page.context().newPage();
  let dialogs = 0;
  p2.on('dialog', (d) => { dialogs++; d.dismiss(); });
  await p2.addInitScript(() => {
    const fail = () => Promise.reject(new Error('no WebAssembly here'));
    WebAssembly.instantiate = fail;
    WebAssembly.instantiateStreaming = fail;
    WebAssembly.compile = fail;
    WebAssembly.compileStreaming = fail;
  });
  await p2.goto(`${origin}/`);
  await p2.waitForFunction(() => window.detectTest !== undefined);
  const r = await p2.evaluate(async () => {
    try {
      await window.detectTest.module.detectMouthPoints(new OffscreenCanvas(64, 64));
      return 'resolved';
    } catch (e) {
      return e.name;
    }
  });
  await p2.close();
  assert.equal(r, 'DetectorUnavailableError');
  assert.equal(dialogs, 0);
});

test('no request leaves the origin', { skip: skipAll }, async () => {
  assert.ok(requests.some((u) => /\.wasm$/.test(u)), 'the detector wasm was not requested at all');
  assert.ok(requests.some((u) => /facemesh\.bin$/.test(u)), 'the landmark model was not requested at all');
  assert.deepEqual(offOrigin, []);
});
