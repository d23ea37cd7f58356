#!/usr/bin/env node
// Tracking speed and accuracy of the built page (dist/), driven through its selector contract:
// a fresh page gets a photo (the time from the file to the placed points is the first face
// detection), then each clip with its reference frame's points (frame 0 of the fixture
// reference), tracked in each mode; the tracks JSON is compared with the reference landmarks as
// `npm run eval` does (eval/metrics.mjs `trackingError`, the 9 named points). bench/run.mjs uses
// `trackBench` for its tracking rows; by hand:
//
//   node scripts/bench-track.mjs [--clips d10,d18,d3] [--modes guided,robust] [--frames N]
//
// Needs `vite build` (dist/) and ../shared/fixtures. Prints one JSON object.
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, startPreview } from './lib/browser.mjs';
import { REF_POINTS, trackingError } from '../eval/metrics.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
export const FIXTURES = resolve(ROOT, process.env.TALKFACE_FIXTURES || '../shared/fixtures');

/** A fixture reference as `trackingError` takes it: the named points only, the first `frames`. */
export function clipReference(name, frames = Infinity) {
  const doc = JSON.parse(readFileSync(join(FIXTURES, 'reference', `${name}.json`), 'utf8'));
  const names = REF_POINTS.filter((n) => doc.points.includes(n));
  const idx = names.map((n) => doc.points.indexOf(n));
  const m = Math.min(frames, doc.frames.length);
  const face = doc.frames.slice(0, m).map((f, k) => !!doc.face[k] && Array.isArray(f));
  return {
    names, face, width: doc.width, height: doc.height,
    frames: doc.frames.slice(0, m).map((f, k) => (face[k] ? idx.map((i) => f[i]) : null)),
  };
}

/** A `.face.json` of the reference's frame 0 (the named points; the page fills the rest). */
function refFaceFile(ref, dir, name) {
  const points = Object.fromEntries(ref.names.map((n, k) => [n, ref.frames[0][k]]));
  const path = join(dir, `${name}.face.json`);
  writeFileSync(path, JSON.stringify({ format: 'talkface.face/1', width: ref.width, height: ref.height, points }));
  return path;
}

async function openPage(browser, server) {
  const context = await browser.newContext({ acceptDownloads: true, viewport: { width: 1280, height: 900 } });
  await context.route('**/*', (route) => {
    const u = route.request().url();
    if (u.startsWith(`${server.origin}/example/`)) return route.abort(); // no built-in example
    if (u.startsWith(server.origin) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
    return route.abort();
  });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e.message || e)));
  await page.goto(server.url, { waitUntil: 'load' });
  await page.waitForFunction(() => document.body.dataset.state, null, { timeout: 60000 });
  return { context, page, errors };
}

const detectDone = (which) =>
  `(() => { const s = document.getElementById('${which}-detect-button').dataset.detect; return s && s !== 'running'; })()`;

/** Seconds from giving the photo to its placed points, and the outcome (`data-detect`). */
async function firstDetection(page, photo) {
  const t0 = Date.now();
  await page.setInputFiles('#photo-input', photo);
  await page.waitForFunction(detectDone('photo'), null, { timeout: 120000 });
  const outcome = await page.$eval('#photo-detect-button', (b) => b.dataset.detect);
  return { seconds: (Date.now() - t0) / 1000, outcome };
}

async function loadClip(page, clip, pointsFile) {
  await page.setInputFiles('#video-input', clip);
  await page.waitForFunction(() => window.talkfaceDebug, null, { timeout: 120000 });
  await page.waitForFunction(detectDone('frame'), null, { timeout: 120000 });
  await page.setInputFiles('#video-points-input', pointsFile);
  await page.waitForFunction(() => /Loaded reference-frame points|error/.test(`${document.getElementById('message').textContent} ${document.getElementById('message').dataset.level}`), null, { timeout: 60000 })
    .catch(async (e) => {
      throw new Error(`${clip}: the points file was not taken (${await page.$eval('#message', (m) => m.textContent)}): ${e.message}`);
    });
}

/** Tracks in `mode`; the page's own timing, its stages, and the tracks JSON (or `failed`: the page's message). */
async function trackOnce(page, mode) {
  await page.selectOption('#mode-select', mode);
  const t0 = Date.now();
  await page.click('#track-button');
  await page.waitForFunction(() => document.body.dataset.state !== 'tracking' && document.getElementById('progress').hidden, null, { timeout: 1800000 });
  const wall = (Date.now() - t0) / 1000;
  const message = await page.$eval('#message', (m) => `${m.dataset.level}: ${m.textContent}`);
  const last = await page.evaluate(() => window.talkfaceDebug?.lastTrack && { ...window.talkfaceDebug.lastTrack, clipFps: window.talkfaceDebug.fps });
  if (!last) return { failed: message };
  const dl = page.waitForEvent('download', { timeout: 60000 });
  await page.click('#tracks-button');
  const d = await dl;
  const tracks = JSON.parse(readFileSync(await d.path(), 'utf8'));
  await d.delete().catch(() => {});
  return { wall, message, ...last, tracks };
}

/** A fixture clip as `trackBench` takes it: its file, its reference frame's points, its reference. */
export function fixtureClip(name, dir) {
  const ref = clipReference(name);
  return { label: name, file: join(FIXTURES, 'video-models', `${name}.mp4`), pointsFile: refFaceFile(ref, dir, name), reference: name };
}

/**
 * For each clip (`{ label, file, pointsFile, reference? }`, `reference` a fixture name) and mode:
 * seconds, frames/s, the worker's stages (ms a frame) and, with a reference, the error against it
 * (mean, p95 and the worst frame's mean over the first `frames` frames); plus the first detection
 * (`photo` on a fresh page). `keepTracks`: each run also holds its tracks JSON (`tracks`).
 */
export async function trackBench(browser, server, { clips, modes = ['guided', 'robust'], frames = 300, photo, keepTracks = false }) {
  const errors = [];
  let first = null;
  const runs = [];
  for (const c of clips) {
    // A fresh page per clip; the first one measures the first face detection.
    const p = await openPage(browser, server);
    try {
      first ??= await firstDetection(p.page, photo);
      await loadClip(p.page, c.file, c.pointsFile);
      for (const mode of modes) {
        const r = await trackOnce(p.page, mode);
        if (r.failed) {
          runs.push({ clip: c.label, asked: mode, failed: r.failed });
          continue;
        }
        const te = c.reference ? trackingError(r.tracks, clipReference(c.reference, frames)) : null;
        const e = te?.overall ?? {};
        if (process.env.BENCH_TRACKS_DIR) writeFileSync(join(process.env.BENCH_TRACKS_DIR, `${c.label}.${mode}.tracks.json`), JSON.stringify(r.tracks));
        runs.push({
          clip: c.label, mode: r.mode, asked: mode, frames: r.frames, seconds: r.seconds, wall: r.wall, fps: r.frames / r.seconds, clipFps: r.clipFps,
          stages: r.stages, found: r.found, mean: e.mean, p95: e.p95, worst: e.worst, worstFrame: te?.worstFrame, message: r.message,
          ...(keepTracks ? { tracks: r.tracks } : {}),
        });
      }
    } finally {
      errors.push(...p.errors);
      await p.context.close();
    }
  }
  return { first, runs, errors };
}

async function main() {
  const arg = (k, d) => {
    const i = process.argv.indexOf(`--${k}`);
    return i > 0 ? process.argv[i + 1] : d;
  };
  const tmp = mkdtempSync(join(os.tmpdir(), 'talkface-track-'));
  const server = await startPreview();
  const browser = await launch();
  try {
    const r = await trackBench(browser, server, {
      clips: arg('clips', 'd10').split(',').map((n) => fixtureClip(n, tmp)),
      modes: arg('modes', 'guided,robust').split(','), frames: Number(arg('frames', 300)),
      photo: join(FIXTURES, 'photos', 'woman-frontal.jpg'),
    });
    console.log(JSON.stringify(r, (k, v) => (typeof v === 'number' ? Math.round(v * 100) / 100 : v), 1));
  } finally {
    await browser.close();
    await server.stop();
    rmSync(tmp, { recursive: true, force: true });
  }
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  main().catch((e) => {
    console.error(`bench-track: error: ${e && e.stack ? e.stack : e}`);
    process.exit(1);
  });
}
