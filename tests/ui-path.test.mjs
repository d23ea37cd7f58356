// The whole user path through the page, in headless Chromium, driven like a person:
// photo and video model in, points by box / drag / points files, track, scrub, play, download
// the WebM and the tracks, then check the WebM with ffprobe / ffmpeg. Also: bad inputs, and a
// video model recorded with Chromium's fake camera. No request may leave the page's origin.
//
// Data: a synthetic face and talking clip made here (always), and the real clips in
// ../shared/fixtures when that folder exists (skipped cleanly otherwise).
import assert from 'node:assert/strict';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, join } from 'node:path';
import { after, before, describe, test } from 'node:test';

import { chromePath, launch, ROOT, startPreview } from './helpers/browser.mjs';
import { haveFfmpeg, probe, psnr, rgbaFrames, rgbaFramesAt, run } from './helpers/media.mjs';
import { drawBox, download, downloadJson, faceFile, imageToPage, message, state, waitMessage, waitState } from './helpers/page.mjs';
import { drawFace, writeClip, writePhoto } from './helpers/synthetic.mjs';

const FIXTURES = join(ROOT, '..', 'shared', 'fixtures');
const haveFixtures = existsSync(join(FIXTURES, 'video-models'));
const missing = !chromePath() ? 'no Chromium (apt-get install chromium)' : !haveFfmpeg() ? 'no ffmpeg/ffprobe (apt-get install ffmpeg)' : null;
const MIN_PSNR = 35;
/** The points the fixtures' references name (MediaPipe landmarks), used for the example's files too. */
const REF_NAMES = ['8.4', '8.3', '8.1', '8.2', '2.2', '2.3', '8.9', '8.10', '2.1'];
/** Automatic placement: mean distance to the reference, the target (tests/detect-accuracy.test.mjs measures 1.4–2.1 px). */
const AUTO_PX = 3;

let server;
let browser;
let dir;
const timings = {};

function timed(name, fn) {
  return async (t) => {
    const t0 = Date.now();
    try {
      await fn(t);
    } finally {
      timings[name] = (Date.now() - t0) / 1000;
    }
  };
}

/** A fresh page; every request that leaves the origin is recorded in `outside`. */
async function openPage({ contextOptions = {}, permissions = [] } = {}) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 860 }, acceptDownloads: true, ...contextOptions });
  if (permissions.length) await context.grantPermissions(permissions, { origin: server.url.replace(/\/$/, '') });
  const outside = [];
  const origin = new URL(server.url).origin;
  context.on('request', (req) => {
    const u = req.url();
    if (!u.startsWith('data:') && !u.startsWith('blob:') && new URL(u).origin !== origin) outside.push(u);
  });
  // Test-only probe: count audio buffers the page starts (the page exposes nothing for this).
  await context.addInitScript(() => {
    const w = window;
    w.__audioStarts = [];
    const orig = AudioBufferSourceNode.prototype.start;
    AudioBufferSourceNode.prototype.start = function (...a) {
      w.__audioStarts.push(this.buffer ? this.buffer.duration : 0);
      return orig.apply(this, a);
    };
  });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(server.url);
  // Wait for the first look to settle: the built-in example (when shipped) or the empty page.
  await page.waitForFunction(() => !document.querySelector('#example-banner').hidden
    || /Drop a photo/.test(document.querySelector('#message').textContent), null, { timeout: 60000 });
  return { context, page, outside, errors };
}

async function closePage(p) {
  assert.deepEqual(p.outside, [], 'requests left the origin');
  assert.deepEqual(p.errors, [], 'uncaught page errors');
  await p.context.close();
}

async function startOwn(page) {
  if (await page.locator('#own-files-button').isVisible()) await page.click('#own-files-button');
}

/** Loads photo + video (+ optional points files) through the file inputs. */
async function loadInputs(page, { photo, video, photoPoints, videoPoints }) {
  await startOwn(page);
  await page.setInputFiles('#photo-input', photo);
  await waitMessage(page, /Photo .* loaded/);
  await page.setInputFiles('#video-input', video);
  await page.waitForFunction((n) => window.talkfaceDebug && document.querySelector('#video-name').textContent === n, basename(video), { timeout: 60000 });
  // The automatic placements finish first: their messages would replace the points files' ones.
  await page.waitForFunction(() => ['photo', 'frame'].every((w) => document.querySelector(`#${w}-detect-button`).dataset.detect !== 'running'), null, { timeout: 60000 });
  if (photoPoints) {
    await page.setInputFiles('#photo-points-input', photoPoints);
    await waitMessage(page, /Loaded photo points/);
  }
  if (videoPoints) {
    await page.setInputFiles('#video-points-input', videoPoints);
    await waitMessage(page, /Loaded reference-frame points/);
  }
  assert.equal(await state(page), 'ready');
}

async function trackAndCheck(page, frameCount) {
  await page.click('#track-button');
  // The progress bar shows while tracking (unless it was too quick to see).
  const sawProgress = await page.waitForFunction(() => {
    const p = document.querySelector('#progress');
    return (!p.hidden && p.dataset.task === 'track') || document.body.dataset.state === 'tracked';
  }, null, { timeout: 30000 }).then(() => true);
  assert.ok(sawProgress);
  await waitState(page, 'tracked', 180000);
  assert.equal(await page.locator('#progress').isHidden(), true, 'progress hidden when idle');
  const m = await message(page);
  assert.match(m.text, new RegExp(`Tracked ${frameCount} frames`));
}

/** The result canvas's pixels as displayed (its size follows the layout). */
function resultPixels(page) {
  return page.evaluate(() => {
    const c = document.querySelector('#result-canvas');
    return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);
  });
}

function goTo(page, index) {
  return page.evaluate((i) => {
    const s = document.querySelector('#frame-slider');
    s.value = String(i);
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, index);
}

/**
 * The preview composes a tracked frame from its tracks (the media worker reads them from the
 * page): at frame `open`, where the synthetic mouth is wide open, the talking photo must differ
 * from the one at the reference frame (≈ the photo) in at least `minPixels` pixels.
 */
async function previewShowsTracks(page, open, minPixels = 50) {
  await goTo(page, 0);
  await page.waitForFunction(() => /^1 \//.test(document.querySelector('#frame-label').textContent));
  await page.waitForTimeout(300);
  const atRef = await resultPixels(page);
  await goTo(page, open);
  let changed = 0;
  for (const t0 = Date.now(); Date.now() - t0 < 10000; await page.waitForTimeout(100)) {
    const now = await resultPixels(page);
    if (now.length !== atRef.length) continue;
    changed = 0;
    for (let i = 0; i < now.length; i += 4) {
      if (Math.abs(now[i] - atRef[i]) + Math.abs(now[i + 1] - atRef[i + 1]) + Math.abs(now[i + 2] - atRef[i + 2]) > 60) changed++;
    }
    if (changed >= minPixels) return changed;
  }
  assert.fail(`the preview of frame ${open + 1} shows no mouth movement (${changed} pixels changed)`);
}

async function scrubAndPlay(page, frameCount) {
  // Click the chart in its middle: the frame follows.
  const chart = await page.locator('#chart').boundingBox();
  await page.mouse.click(chart.x + chart.width / 2, chart.y + chart.height / 2);
  await page.waitForFunction((n) => {
    const v = Number(document.querySelector('#frame-slider').value);
    return Math.abs(v - (n - 1) / 2) <= 2;
  }, frameCount, { timeout: 10000 });
  // Arrow keys step frames.
  const before = Number(await page.inputValue('#frame-slider'));
  await page.locator('body').press('ArrowRight');
  await page.waitForFunction((b) => Number(document.querySelector('#frame-slider').value) === b + 1, before);
  // Play from the start for a moment (space bar toggles).
  await page.evaluate(() => {
    const s = document.querySelector('#frame-slider');
    s.value = '0';
    s.dispatchEvent(new Event('input', { bubbles: true }));
  });
  await page.click('#play-button');
  await page.waitForFunction(() => Number(document.querySelector('#frame-slider').value) >= 6, null, { timeout: 15000 });
  await page.locator('body').press(' ');
  await page.waitForFunction(() => document.querySelector('#play-button').getAttribute('aria-pressed') === 'false');
}

/** Exports, saves the WebM and checks it against the model and the photo. */
async function exportAndCheck(page, { name, model, photo, photoSize, mouthBox, expectAudio }) {
  const t0 = Date.now();
  const downloaded = page.waitForEvent('download', { timeout: 300000 });
  await page.click('#export-button');
  const d = await downloaded;
  const out = join(dir, d.suggestedFilename());
  await d.saveAs(out);
  const secs = (Date.now() - t0) / 1000;
  await waitState(page, 'tracked');
  assert.equal(d.suggestedFilename(), name);
  const msg = await message(page);
  assert.match(msg.text, /Downloaded/);

  const got = probe(out);
  const want = probe(model);
  assert.match(got.format, /webm|matroska/);
  assert.ok(['vp9', 'vp8'].includes(got.video.codec), `video codec ${got.video.codec}`);
  assert.equal(got.video.width, photoSize.width);
  assert.equal(got.video.height, photoSize.height);
  assert.ok(Math.abs(got.video.frames - want.video.frames) <= 1, `frames ${got.video.frames} vs ${want.video.frames}`);
  const fps = want.video.fps || 30;
  assert.ok(Math.abs(got.duration - want.duration) <= 1 / fps + 0.01, `duration ${got.duration} vs ${want.duration}`);
  if (expectAudio) {
    assert.ok(got.audio, 'audio present');
    assert.equal(got.audio.codec, 'opus');
  } else {
    assert.equal(got.audio, null, 'no audio track');
    assert.match(msg.text, /silent/);
  }

  // First frame ≈ photo; far from the mouth, every sampled frame ≈ photo.
  const { width: w, height: h } = photoSize;
  const [ref] = rgbaFrames(photo, w, h, 1);
  const n = got.video.frames;
  const picks = [0, Math.floor(n / 3), Math.floor((2 * n) / 3), n - 1];
  const frames = rgbaFramesAt(out, w, h, picks);
  const first = psnr(frames.get(0), ref, w, h);
  assert.ok(first >= MIN_PSNR, `first frame PSNR ${first.toFixed(1)} dB`);
  const outside = (x, y) => x < mouthBox.x0 || x > mouthBox.x1 || y < mouthBox.y0 || y > mouthBox.y1;
  const worst = Math.min(...picks.map((i) => psnr(frames.get(i), ref, w, h, outside)));
  assert.ok(worst >= MIN_PSNR, `PSNR outside the mouth-and-chin box ${worst.toFixed(1)} dB`);
  return { out, secs, fps: n / secs, first, worst, probe: got };
}

async function tracksCheck(page, frameCount, width, height) {
  const t = await downloadJson(page, '#tracks-button', join(dir, 'tracks.json'));
  assert.match(t.name, /\.tracks\.json$/);
  assert.equal(t.json.points.length, 26);
  assert.ok(t.json.points.includes('8.4') && t.json.points.includes('2.1'));
  assert.equal(t.json.frames.length, frameCount);
  assert.equal(t.json.states.length, frameCount);
  assert.ok(t.json.fps > 0);
  for (const f of [t.json.frames[0], t.json.frames.at(-1)]) {
    assert.equal(f.length, 26);
    for (const [x, y] of f) assert.ok(x >= 0 && x <= width && y >= 0 && y <= height, `point ${x},${y} inside the frame`);
  }
  return t.json;
}

/** Mouth-and-chin box from a (partial) set of photo points: generous, the chin moves. */
function mouthBoxFrom(points, w, h) {
  const xs = Object.values(points).map((p) => p[0]);
  const ys = Object.values(points).map((p) => p[1]);
  const mw = points['8.3'][0] - points['8.4'][0];
  return {
    x0: Math.max(0, Math.min(...xs) - 0.6 * mw), x1: Math.min(w, Math.max(...xs) + 0.6 * mw),
    y0: Math.max(0, Math.min(...ys) - 0.5 * mw), y1: Math.min(h, Math.max(...ys) + 0.6 * mw),
  };
}

describe('talkface page, the whole user path', { skip: missing ?? false }, () => {
  before(async () => {
    dir = mkdtempSync(join(tmpdir(), 'talkface-ui-'));
    server = await startPreview();
    browser = await launch([
      '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream',
      `--use-file-for-fake-video-capture=${join(dir, 'camera.y4m')}`,
    ]);
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
    if (dir) rmSync(dir, { recursive: true, force: true });
    console.log(`ui-path timings (s): ${JSON.stringify(timings)}`);
  });

  test('synthetic photo and clip: boxes, drag, undo, track, scrub, play, export, tracks', timed('synthetic', async () => {
    const photoFile = join(dir, 'face.png');
    const clipFile = join(dir, 'talking.mp4');
    const photo = await writePhoto(photoFile, 400, 480);
    const clip = await writeClip(clipFile, { frames: 75, container: 'mp4' });
    const p = await openPage();
    const { page } = p;
    await loadInputs(page, { photo: photoFile, video: clipFile });
    assert.deepEqual(await page.evaluate(() => window.talkfaceDebug), { frameCount: 75, fps: 30, hasAudio: true });

    // Points from a box drawn around the lips, on the photo and on the reference frame.
    const pad = 2;
    const box = (l) => ({ x0: l.x0 - pad, y0: l.y0 - pad, x1: l.x1 + pad, y1: l.y1 + pad });
    await drawBox(page, '#photo-box-button', '#photo-canvas', 400, 480, box(photo.lips));
    await drawBox(page, '#frame-box-button', '#frame-canvas', clip.w, clip.h, box(clip.lips));
    await page.waitForTimeout(200);

    // Save, drag 8.2 down with the mouse, save again, undo (Ctrl+Z), save: back where it was.
    const saved0 = (await downloadJson(page, '#photo-save', join(dir, 'a.face.json'))).json;
    assert.equal(saved0.format, 'talkface.face/1');
    assert.equal(Object.keys(saved0.points).length, 26);
    const [x, y] = saved0.points['8.2'];
    const from = await imageToPage(page, '#photo-canvas', 400, 480, x, y);
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    await page.mouse.move(from.x + 1, from.y + 6, { steps: 3 });
    await page.mouse.move(from.x + 2, from.y + 12, { steps: 3 });
    await page.mouse.up();
    const saved1 = (await downloadJson(page, '#photo-save', join(dir, 'b.face.json'))).json;
    assert.ok(saved1.points['8.2'][1] > y + 3, 'dragging moved 8.2 down');
    await page.keyboard.press('Control+z');
    const saved2 = (await downloadJson(page, '#photo-save', join(dir, 'c.face.json'))).json;
    assert.deepEqual(saved2.points['8.2'], saved0.points['8.2'], 'undo restored 8.2');
    await page.keyboard.press('Control+Shift+z');
    const saved3 = (await downloadJson(page, '#photo-save', join(dir, 'd.face.json'))).json;
    assert.deepEqual(saved3.points['8.2'], saved1.points['8.2'], 'redo moved it again');
    await page.keyboard.press('Control+z');

    // Points dragged into nonsense: a visible warning, no crash; undo clears it.
    assert.equal(await page.locator('#photo-problems li').count(), 0);
    const up = await imageToPage(page, '#photo-canvas', 400, 480, x, saved0.points['8.1'][1] - 15);
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    await page.mouse.move(up.x, (from.y + up.y) / 2, { steps: 3 });
    await page.mouse.move(up.x, up.y, { steps: 3 });
    await page.mouse.up();
    await page.waitForFunction(() => /8\.2/.test(document.querySelector('#photo-problems').textContent));
    await page.keyboard.press('Control+z');
    await page.waitForFunction(() => document.querySelectorAll('#photo-problems li').length === 0);

    await trackAndCheck(page, 75);
    // Frame 7: the synthetic mouth's first widest opening (sin at 1.2 Hz, 30 fps).
    console.log(`preview: ${await previewShowsTracks(page, 6)} pixels changed at frame 7`);
    await scrubAndPlay(page, 75);
    assert.ok((await page.evaluate(() => window.__audioStarts)).some((d) => Math.abs(d - 2.5) < 0.2), 'the model audio played');

    const mouthBox = mouthBoxFrom(saved0.points, 400, 480);
    const r = await exportAndCheck(page, {
      name: 'face-talking.webm', model: clipFile, photo: photoFile, photoSize: { width: 400, height: 480 }, mouthBox, expectAudio: true,
    });
    console.log(`synthetic export: ${r.probe.video.codec}, ${r.probe.video.frames} frames, first ${r.first.toFixed(1)} dB, outside ${r.worst.toFixed(1)} dB`);
    await tracksCheck(page, 75, clip.w, clip.h);
    await closePage(p);
  }));

  for (const c of [
    { clip: 'd18.webm', ref: 'd18.json', photo: 'woman-frontal.jpg', photoRef: 'woman-frontal.json', out: 'woman-frontal-talking.webm' },
    { clip: 'd10.mp4', ref: 'd10.json', photo: 'mona-lisa.jpg', photoRef: 'mona-lisa.json', out: 'mona-lisa-talking.webm' },
  ]) {
    test(`fixtures: ${c.photo} + ${c.clip} with reference points files`, { skip: haveFixtures ? false : 'no ../shared/fixtures' }, timed(c.clip, async () => {
      const ref = JSON.parse(readFileSync(join(FIXTURES, 'reference', c.ref), 'utf8'));
      const pref = JSON.parse(readFileSync(join(FIXTURES, 'reference', c.photoRef), 'utf8'));
      const videoPoints = join(dir, `${c.clip}.face.json`);
      const photoPoints = join(dir, `${c.photo}.face.json`);
      writeFileSync(videoPoints, faceFile(ref.width, ref.height, Object.fromEntries(ref.points.map((n, i) => [n, ref.frames[0][i]]))));
      writeFileSync(photoPoints, faceFile(pref.width, pref.height, pref.points));
      const p = await openPage();
      const { page } = p;
      const model = join(FIXTURES, 'video-models', c.clip);
      const photo = join(FIXTURES, 'photos', c.photo);
      await loadInputs(page, { photo, video: model, photoPoints, videoPoints });
      const dbg = await page.evaluate(() => window.talkfaceDebug);
      assert.equal(dbg.frameCount, ref.n_frames);
      assert.equal(dbg.hasAudio, true);
      const t0 = Date.now();
      await trackAndCheck(page, ref.n_frames);
      const trackSecs = (Date.now() - t0) / 1000;
      await scrubAndPlay(page, ref.n_frames);
      const r = await exportAndCheck(page, {
        name: c.out, model, photo, photoSize: { width: pref.width, height: pref.height },
        mouthBox: mouthBoxFrom(pref.points, pref.width, pref.height), expectAudio: true,
      });
      console.log(`${c.clip}: track ${trackSecs.toFixed(1)} s (${(ref.n_frames / trackSecs).toFixed(0)} fps), export ${r.secs.toFixed(1)} s (${r.fps.toFixed(1)} fps), first ${r.first.toFixed(1)} dB, outside ${r.worst.toFixed(1)} dB`);
      await tracksCheck(page, ref.n_frames, ref.width, ref.height);
      await closePage(p);
    }));
  }

  test('automatic placement: a dropped photo and a video model get their 26 points by themselves, then track and export', timed('auto', async () => {
    // The fixtures' frontal photo and d18 (references: MediaPipe's own landmarks) when present, else
    // the example's photo and model (references: their hand-placed points files).
    const photo = haveFixtures ? join(FIXTURES, 'photos', 'woman-frontal.jpg') : join(ROOT, 'public', 'example', 'photo.png');
    const model = haveFixtures ? join(FIXTURES, 'video-models', 'd18.mp4') : join(ROOT, 'public', 'example', 'model.webm');
    let photoRef;
    let frameRef;
    if (haveFixtures) {
      photoRef = JSON.parse(readFileSync(join(FIXTURES, 'reference', 'woman-frontal.json'), 'utf8')).points;
      const d18 = JSON.parse(readFileSync(join(FIXTURES, 'reference', 'd18.json'), 'utf8'));
      frameRef = Object.fromEntries(d18.points.map((n, k) => [n, d18.frames[0][k]]));
    } else {
      const named = (f) => {
        const all = JSON.parse(readFileSync(join(ROOT, 'public', 'example', f), 'utf8')).points;
        return Object.fromEntries(REF_NAMES.map((n) => [n, all[n]]));
      };
      photoRef = named('photo.face.json');
      frameRef = named('model.face.json');
    }
    const p = await openPage();
    const { page } = p;
    await startOwn(page);
    // Dropped on the photo zone, as a person would.
    const dt = await page.evaluateHandle(([data, name]) => {
      const bytes = Uint8Array.from(atob(data), (ch) => ch.charCodeAt(0));
      const t = new DataTransfer();
      t.items.add(new File([bytes], name, { type: name.endsWith('.png') ? 'image/png' : 'image/jpeg' }));
      return t;
    }, [readFileSync(photo).toString('base64'), basename(photo)]);
    await page.dispatchEvent('#photo-drop', 'drop', { dataTransfer: dt });
    // The chip shows while the face is searched.
    await page.waitForFunction(() => document.querySelector('#photo-detect-status').dataset.state === 'running'
      || document.querySelector('#photo-detect-button').dataset.detect === 'placed', null, { timeout: 10000 });
    await page.setInputFiles('#video-input', model);
    const placed = (which) => page.waitForFunction((w) => {
      const d = document.querySelector(`#${w}-detect-button`).dataset.detect;
      if (d && d !== 'running' && d !== 'placed') throw new Error(`${w}: automatic placement ended as ${d}: ${document.querySelector('#message').textContent}`);
      return d === 'placed';
    }, which, { timeout: 90000 });
    await placed('photo');
    await placed('frame');
    assert.equal(await page.locator('#photo-detect-status').isHidden(), true, 'the chip is gone');
    const m = await message(page);
    assert.equal(m.level, 'info', m.text);
    assert.match(m.text, /26 points placed on the reference frame automatically/);
    assert.equal(await state(page), 'ready');

    const mean = (got, ref) => {
      const names = Object.keys(ref);
      return names.reduce((a, n) => a + Math.hypot(got[n][0] - ref[n][0], got[n][1] - ref[n][1]), 0) / names.length;
    };
    const savedPhoto = (await downloadJson(page, '#photo-save', join(dir, 'auto-photo.face.json'))).json;
    const savedFrame = (await downloadJson(page, '#frame-save', join(dir, 'auto-frame.face.json'))).json;
    assert.equal(Object.keys(savedPhoto.points).length, 26);
    assert.equal(Object.keys(savedFrame.points).length, 26);
    const ePhoto = mean(savedPhoto.points, photoRef);
    const eFrame = mean(savedFrame.points, frameRef);
    console.log(`auto placement: ${basename(photo)} ${ePhoto.toFixed(2)} px, ${basename(model)} frame 0 ${eFrame.toFixed(2)} px (mean over ${Object.keys(photoRef).length} reference points)`);
    assert.ok(ePhoto <= AUTO_PX, `photo points ${ePhoto.toFixed(2)} px from the reference on average`);
    assert.ok(eFrame <= AUTO_PX, `reference frame points ${eFrame.toFixed(2)} px from the reference on average`);

    // "Detect points" again is one undoable step; before it, the load's placement is one too.
    await page.click('#photo-detect-button');
    await placed('photo');
    await page.click('#photo-undo');
    await page.click('#photo-undo');
    await page.click('#photo-save');
    await waitMessage(page, /no points to save/);
    await page.click('#photo-redo');
    const again = (await downloadJson(page, '#photo-save', join(dir, 'auto-photo2.face.json'))).json;
    assert.ok(mean(again.points, savedPhoto.points) < 0.5, 'redo brings the placed points back');

    const frames = Number((await page.evaluate(() => window.talkfaceDebug)).frameCount);
    await trackAndCheck(page, frames);
    const size = (await page.textContent('#photo-dims')).split('×').map(Number);
    await exportAndCheck(page, {
      name: `${basename(photo).replace(/\.[^.]*$/, '')}-talking.webm`, model, photo, photoSize: { width: size[0], height: size[1] },
      mouthBox: mouthBoxFrom(savedPhoto.points, size[0], size[1]), expectAudio: true,
    });
    await closePage(p);
  }));

  test('bad inputs give clear messages and the page stays usable', timed('bad-inputs', async () => {
    const fake = join(dir, 'not-a-photo.jpg');
    writeFileSync(fake, 'this is a text file, renamed\n');
    const good = join(dir, 'good.png');
    const photo = await writePhoto(good, 320, 384);
    const big = join(dir, 'huge.png');
    run('ffmpeg', ['-v', 'error', '-y', '-f', 'lavfi', '-i', 'color=c=0x886655:s=6000x6000', '-frames:v', '1', big]);
    const full = join(dir, 'full.mp4');
    await writeClip(full, { frames: 60, container: 'mp4' });
    const truncated = join(dir, 'truncated.mp4');
    writeFileSync(truncated, readFileSync(full).subarray(0, 6000));
    const silent = join(dir, 'silent.webm');
    const sclip = await writeClip(silent, { frames: 45, container: 'webm', audio: false });
    const otherPoints = join(dir, 'other.face.json');
    writeFileSync(otherPoints, faceFile(1024, 768, { '8.4': [400, 500], '8.3': [600, 500], '8.1': [500, 480], '8.2': [500, 530] }));

    const p = await openPage();
    const { page } = p;
    await startOwn(page);
    const expectError = async (input, file, re) => {
      await page.setInputFiles(input, file);
      const m = await waitMessage(page, re);
      assert.equal(m.level, 'error', m.text);
    };
    await expectError('#photo-input', fake, /not an image/);
    assert.equal(await state(page), 'empty');
    await expectError('#video-input', truncated, /truncated|damaged/);
    await expectError('#video-input', fake, /not a video|neither/);

    await page.setInputFiles('#photo-input', big);
    const mb = await waitMessage(page, /6000×6000/, 60000);
    assert.equal(mb.level, 'warning');
    assert.match(mb.text, /scaled down to 2048×2048/);
    // A plain picture has no face: a warning, a chip on the image, the box suggested.
    await page.waitForFunction(() => document.querySelector('#photo-detect-button').dataset.detect === 'none', null, { timeout: 90000 });
    const nf = await message(page);
    assert.equal(nf.level, 'warning');
    assert.match(nf.text, /scaled down to 2048×2048.*No face found in the photo: draw a box around the lips/);
    assert.match(await page.textContent('#photo-detect-status'), /No face found/);
    assert.equal(await page.locator('#photo-box-button.suggest').count(), 1);

    // A photo dropped on the photo zone, and one pasted (Ctrl+V) onto the page.
    const b64 = readFileSync(good).toString('base64');
    const dt = await page.evaluateHandle((data) => {
      const bytes = Uint8Array.from(atob(data), (ch) => ch.charCodeAt(0));
      const t = new DataTransfer();
      t.items.add(new File([bytes], 'dropped.png', { type: 'image/png' }));
      return t;
    }, b64);
    await page.dispatchEvent('#photo-drop', 'drop', { dataTransfer: dt });
    await waitMessage(page, /dropped\.png.* loaded/);
    await page.evaluate((data) => {
      const bytes = Uint8Array.from(atob(data), (ch) => ch.charCodeAt(0));
      const t = new DataTransfer();
      t.items.add(new File([bytes], 'image.png', { type: 'image/png' }));
      window.dispatchEvent(new ClipboardEvent('paste', { clipboardData: t, bubbles: true }));
    }, b64);
    await waitMessage(page, /pasted\.png.* loaded/);

    await page.setInputFiles('#photo-input', good);
    await waitMessage(page, /good\.png.* loaded/);
    await expectError('#photo-points-input', otherPoints, /1024×768.*320×384|another image/);

    await page.setInputFiles('#video-input', silent);
    const ms = await waitMessage(page, /no audio/);
    assert.equal(ms.level, 'warning');
    assert.equal((await page.evaluate(() => window.talkfaceDebug)).hasAudio, false);
    assert.equal(await state(page), 'ready');

    // Still usable: place points by boxes, track, export a silent video.
    const pad = 2;
    await drawBox(page, '#photo-box-button', '#photo-canvas', 320, 384, { x0: photo.lips.x0 - pad, y0: photo.lips.y0 - pad, x1: photo.lips.x1 + pad, y1: photo.lips.y1 + pad });
    await drawBox(page, '#frame-box-button', '#frame-canvas', sclip.w, sclip.h, { x0: sclip.lips.x0 - pad, y0: sclip.lips.y0 - pad, x1: sclip.lips.x1 + pad, y1: sclip.lips.y1 + pad });
    await trackAndCheck(page, 45);
    const saved = (await downloadJson(page, '#photo-save', join(dir, 'good.face.json'))).json;
    await exportAndCheck(page, {
      name: 'good-talking.webm', model: silent, photo: good, photoSize: { width: 320, height: 384 },
      mouthBox: mouthBoxFrom(saved.points, 320, 384), expectAudio: false,
    });

    // A video model without a face: no points on its frame, and guided tracking (the default)
    // refuses it with an error; no tracks, nothing to export.
    const faceless = join(dir, 'faceless.mp4');
    run('ffmpeg', ['-v', 'error', '-y', '-f', 'lavfi', '-i', 'testsrc2=s=320x240:r=30:d=1', '-pix_fmt', 'yuv420p', '-c:v', 'libx264', faceless]);
    await page.setInputFiles('#video-input', faceless);
    await page.waitForFunction(() => document.querySelector('#frame-detect-button').dataset.detect === 'none', null, { timeout: 90000 });
    await drawBox(page, '#frame-box-button', '#frame-canvas', 320, 240, { x0: 130, y0: 150, x1: 190, y1: 180 });
    assert.equal(await page.locator('#mode-select').inputValue(), 'guided');
    await page.click('#track-button');
    const nf2 = await waitMessage(page, /No face was found in the video model/, 60000);
    assert.equal(nf2.level, 'error');
    assert.equal(await state(page), 'ready');
    assert.equal(await page.locator('#export-button').isDisabled(), true, 'nothing to export');
    assert.equal(await page.locator('#tracks-button').isDisabled(), true, 'no tracks');
    await closePage(p);
  }));

  test('cancel stops tracking and export, and the page goes on', timed('cancel', async () => {
    const photoFile = join(dir, 'c.png');
    const clipFile = join(dir, 'long.webm');
    const photo = await writePhoto(photoFile, 320, 384);
    const clip = await writeClip(clipFile, { frames: 450, container: 'webm' });
    const p = await openPage();
    const { page } = p;
    await loadInputs(page, { photo: photoFile, video: clipFile });
    await drawBox(page, '#frame-box-button', '#frame-canvas', clip.w, clip.h, clip.lips);
    await drawBox(page, '#photo-box-button', '#photo-canvas', 320, 384, photo.lips);
    // Guided tracking (the default: the face detector, then NCC, frame by frame): Esc stops it.
    assert.equal(await page.locator('#mode-select').inputValue(), 'guided');
    await page.click('#track-button');
    await waitState(page, 'tracking', 10000);
    await page.waitForFunction(() => Number(document.querySelector('#progress').value) > 0, null, { timeout: 60000 });
    await page.keyboard.press('Escape');
    await waitMessage(page, /Tracking cancelled/);
    assert.equal(await state(page), 'ready');
    assert.equal(await page.locator('#progress').isHidden(), true);
    // The rest with robust tracking (quicker).
    await page.selectOption('#mode-select', 'robust');
    await page.click('#track-button');
    await waitState(page, 'tracking', 10000);
    await page.click('#cancel-button');
    await waitMessage(page, /cancelled/);
    assert.equal(await state(page), 'ready');
    assert.equal(await page.locator('#progress').isHidden(), true);
    await trackAndCheck(page, 450);
    await page.click('#export-button');
    await waitState(page, 'exporting', 10000);
    await page.waitForFunction(() => Number(document.querySelector('#progress').value) > 0, null, { timeout: 20000 });
    await page.click('#cancel-button');
    await waitMessage(page, /Export cancelled/);
    assert.equal(await state(page), 'tracked');

    // Another reference frame: frames after it are tracked forward, before it backward.
    await page.evaluate(() => {
      const s = document.querySelector('#frame-slider');
      s.value = '300';
      s.dispatchEvent(new Event('input', { bubbles: true }));
    });
    await page.waitForFunction(() => document.querySelector('#frame-label').textContent.startsWith('301 /'));
    await page.click('#set-ref-button');
    await waitMessage(page, /Frame 301 is now the reference frame/);
    assert.equal(await state(page), 'ready');
    await trackAndCheck(page, 450);
    const tracks = await downloadJson(page, '#tracks-button', join(dir, 'ref300.tracks.json'));
    assert.equal(tracks.json.referenceFrame, 300);
    assert.equal(tracks.json.frames.length, 450);
    await closePage(p);
  }));

  test('the built-in example opens by itself, labelled, and gives way to own files', {
    skip: existsSync(join(ROOT, 'dist', 'example', 'model.webm')) ? false : 'no built-in example in dist/ (public/example/) yet',
  }, timed('example', async () => {
    const p = await openPage();
    const { page } = p;
    assert.equal(await page.locator('#example-banner').isVisible(), true);
    assert.match(await page.textContent('#example-banner'), /Example/i);
    await waitState(page, 'tracked', 120000);
    await page.click('#own-files-button');
    assert.equal(await state(page), 'empty');
    assert.equal(await page.locator('#example-banner').isVisible(), false);
    await closePage(p);
  }));

  test('an engine build without Tracker is a load error that says so (no stand-in)', timed('no-tracker', async (t) => {
    // The built points worker with `Tracker` taken out of the engine module's exports, as an old
    // wasm-pkg/ would have it.
    const context = await browser.newContext({ viewport: { width: 1280, height: 860 } });
    let patched = false;
    await context.route(/\/assets\/points\.worker-[^/]*\.js$/, async (route) => {
      const r = await route.fetch();
      const body = await r.text();
      const out = body.replace(/\bTracker:\(\)=>[\w$]+,/, '');
      patched = out !== body;
      await route.fulfill({ response: r, body: out });
    });
    const page = await context.newPage();
    await page.goto(server.url);
    await page.waitForFunction(() => /engine/i.test(document.querySelector('#message').textContent)
      && document.querySelector('#message').dataset.level === 'error' || !document.querySelector('#example-banner').hidden, null, { timeout: 30000 });
    if (!patched) {
      await context.close();
      t.skip('the points worker chunk has no `Tracker:()=>` export entry to take out (bundler output changed)');
      return;
    }
    const m = await message(page);
    assert.equal(m.level, 'error');
    assert.match(m.text, /The engine failed to load: this engine build has no Tracker: rebuild it with bash scripts\/build-wasm\.sh/);
    assert.equal(await state(page), 'empty');
    await context.close();
  }));

  test('record a video model with the (fake) webcam and use it', timed('record', async () => {
    // Chromium's fake camera plays this clip; its fake microphone beeps.
    const cam = join(dir, 'camera.mp4');
    await writeClip(cam, { frames: 90, container: 'mp4', audio: false });
    run('ffmpeg', ['-v', 'error', '-y', '-i', cam, '-pix_fmt', 'yuv420p', '-f', 'yuv4mpegpipe', join(dir, 'camera.y4m')]);
    const photoFile = join(dir, 'r.png');
    const photo = await writePhoto(photoFile, 320, 384);
    const p = await openPage({ permissions: ['camera', 'microphone'] });
    const { page } = p;
    await startOwn(page);
    await page.setInputFiles('#photo-input', photoFile);
    await waitMessage(page, /loaded/);
    await page.click('#record-button');
    await page.waitForFunction(() => document.querySelector('#record-dialog').dataset.phase === 'live');
    await page.selectOption('#rec-seconds', '3');
    await page.click('#rec-start');
    await page.waitForFunction(() => document.querySelector('#record-dialog').dataset.phase === 'recording', null, { timeout: 10000 });
    await page.waitForFunction(() => document.querySelector('#record-dialog').dataset.phase === 'review', null, { timeout: 20000 });
    // Retake once, then use the second take.
    await page.click('#rec-retake');
    await page.click('#rec-start');
    await page.waitForFunction(() => document.querySelector('#record-dialog').dataset.phase === 'review', null, { timeout: 20000 });
    await page.click('#rec-use');
    await page.waitForFunction(() => window.talkfaceDebug && /^recording-/.test(document.querySelector('#video-name').textContent), null, { timeout: 30000 });
    const dbg = await page.evaluate(() => window.talkfaceDebug);
    assert.ok(dbg.frameCount >= 30, `recorded ${dbg.frameCount} frames`);
    assert.equal(dbg.hasAudio, true);
    assert.equal(await state(page), 'ready');
    await drawBox(page, '#photo-box-button', '#photo-canvas', 320, 384, photo.lips);
    // The fake camera's frames are the synthetic clip's, scaled to the recording size.
    const size = await page.evaluate(() => document.querySelector('#frame-dims').textContent);
    const [fw, fh] = size.split(' ')[0].split('×').map(Number);
    const k = Math.min(fw / 320, fh / 320);
    const ox = (fw - 320 * k) / 2;
    const oy = (fh - 320 * k) / 2;
    const l = drawFace(320, 320, { open: 0 }).lips;
    await drawBox(page, '#frame-box-button', '#frame-canvas', fw, fh, { x0: ox + l.x0 * k, y0: oy + l.y0 * k, x1: ox + l.x1 * k, y1: oy + l.y1 * k });
    await trackAndCheck(page, dbg.frameCount);
    const [d] = await Promise.all([page.waitForEvent('download', { timeout: 120000 }), page.click('#export-button')]);
    const out = join(dir, 'recorded-out.webm');
    await d.saveAs(out);
    const got = probe(out);
    assert.ok(['vp8', 'vp9'].includes(got.video.codec));
    assert.ok(Math.abs(got.video.frames - dbg.frameCount) <= 1, `${got.video.frames} vs ${dbg.frameCount}`);
    assert.equal(got.audio?.codec, 'opus');
    await closePage(p);
  }));
});
