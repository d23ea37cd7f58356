// `npm run eval` (scripts/eval.sh → scripts/eval.mjs) on a tiny input: the built-in example
// (public/example/photo.png and its hand-placed points, the synthetic model.webm and its exact
// tracks as the reference), first 30 frames, modes robust and fixed. Checks the JSON's fields and
// that the values are sane; bad arguments give one `eval: error:` line and exit 2. Needs the
// built page (dist/, as `npm test` builds it), Chromium and ffmpeg; skips cleanly without them.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { findChrome } from '../scripts/lib/browser.mjs';
import { headFree, headScale, mouthBox, openingCurve, pearson, psnrOutside, quantile, summary, trackingError } from '../eval/metrics.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const EX = join(ROOT, 'public/example');
const TMP = mkdtempSync(join(tmpdir(), 'talkface-eval-test-'));
process.on('exit', () => rmSync(TMP, { recursive: true, force: true }));
const FRAMES = 30;

const has = (cmd) => spawnSync('sh', ['-c', `command -v ${cmd}`]).status === 0;
let chrome = null;
try {
  chrome = findChrome();
} catch {
  chrome = null;
}
const skip = !has('ffmpeg') || !has('ffprobe') ? 'ffmpeg is not installed'
  : !chrome ? 'no Chromium found'
    : !existsSync(join(ROOT, 'dist/index.html')) ? 'dist/ is not built (npm test builds it)'
      : !existsSync(join(EX, 'model.webm')) ? 'no built-in example' : false;

function evalCli(args, env = {}) {
  const r = spawnSync(process.execPath, [join(ROOT, 'scripts/eval.mjs'), ...args], {
    cwd: ROOT, encoding: 'utf8', timeout: 300_000, env: { ...process.env, ...env },
  });
  return { code: r.status, stdout: r.stdout || '', stderr: r.stderr || '' };
}

function oneError(r, re) {
  assert.equal(r.code, 2, `exit code ${r.code}\n${r.stdout}\n${r.stderr}`);
  const lines = r.stderr.split('\n').filter((l) => l.trim());
  assert.equal(lines.length, 1, `one line on stderr, got:\n${r.stderr}`);
  assert.match(lines[0], /^eval: error: /);
  assert.match(lines[0], re);
}

test('the measures on known values', () => {
  assert.equal(pearson([1, 2, 3, 4], [2, 4, 6, 8]), 1);
  assert.ok(Math.abs(pearson([1, 2, 3, 4], [8, 6, 4, 2]) + 1) < 1e-12);
  assert.equal(pearson([1, NaN, 3, 4, 5], [1, 100, 3, 4, 5.5]), pearson([1, 3, 4, 5], [1, 3, 4, 5.5]), 'NaN pairs left out');
  assert.ok(Math.abs(pearson([1, 3, 4, 5], [1, 3, 4, 5.5]) - 0.99531) < 1e-5);
  assert.ok(Number.isNaN(pearson([1, 1, 1], [1, 2, 3])), 'no spread: NaN');
  assert.equal(quantile([0, 10], 0.95), 9.5);
  assert.deepEqual(summary([1, 5, NaN, 3]), { mean: 3, p95: 4.8, worst: 5, worstFrame: 1, n: 3 });
  const tracks = { points: ['8.4', '8.3', '8.1', '8.2'], frames: [[[0, 0], [10, 0], [5, -2], [5, 2]], [[3, 4], [10, 0], [5, -2], [5, 2]]] };
  const ref = { names: ['8.4', '8.3'], frames: [[[0, 0], [10, 0]], [[0, 0], [10, 0]]], face: [true, true] };
  const e = trackingError(tracks, ref);
  assert.equal(e.points['8.4'].worst, 5);
  assert.equal(e.points['8.4'].worstFrame, 1);
  assert.equal(e.overall.mean, 5 / 4);
  assert.equal(e.worstFrame.frame, 1);
  const c = openingCurve([{ '8.4': [0, 0], '8.3': [50, 0], '2.2': [25, 0], '2.3': [25, 1] }, null, { '8.4': [0, 0], '8.3': [40, 0], '2.2': [25, 0], '2.3': [25, 10] }]);
  assert.equal(c.mw0, 50);
  assert.deepEqual(c.ratio.map((v) => (Number.isNaN(v) ? 'NaN' : v)), [0.02, 'NaN', 0.2]);
  // A step towards the camera: eyes 60 → 90 px apart, the gap 1.5× as wide; head-free, nothing changed.
  const scale = headScale([[0, 0, 10, 0, 70, 0], [0, 0, 0, 5, 90, 5], null]);
  assert.deepEqual(scale.map((v) => (Number.isNaN(v) ? 'NaN' : v)), [1, 1.5, 'NaN']);
  assert.deepEqual(headFree([0.2, 0.3, 0.2], scale).map((v) => (Number.isNaN(v) ? 'NaN' : Math.round(v * 1e9) / 1e9)), [0.2, 0.2, 'NaN']);
  const box = mouthBox({ '8.4': [10, 20], '8.3': [30, 20], '8.1': [20, 15], '2.1': [20, 40] }, 100, 100);
  assert.deepEqual(box, { x0: 0, x1: 42, y0: 5, y1: 52 });
  const a = new Uint8Array(4 * 4 * 4).fill(100);
  const b = Uint8Array.from(a);
  b[0] = 0; // pixel (0, 0) differs: inside the box it does not count
  assert.equal(psnrOutside(a, b, 4, 4, { x0: 0, x1: 1, y0: 0, y1: 1 }), Infinity);
  const p = psnrOutside(a, b, 4, 4, null);
  assert.ok(Math.abs(p - 10 * Math.log10((255 * 255 * 48) / 10000)) < 1e-9, `PSNR ${p}`);
});

test('bad arguments and inputs: one eval: error: line, exit 2; nothing to measure: a clean skip', () => {
  oneError(evalCli(['--frobnicate']), /unknown argument "--frobnicate"/);
  oneError(evalCli(['--modes', 'robust,sideways']), /--modes takes modes from .*not "sideways"/);
  oneError(evalCli(['--frames', '1.5']), /--frames needs a whole number/);
  oneError(evalCli(['--video-ref', 'x.json']), /--video-ref must follow the --video/);
  oneError(evalCli(['--no-fixtures', '--video', join(TMP, 'missing.mp4'), '--photo', join(EX, 'photo.png')]), /missing\.mp4/);
  oneError(evalCli(['--no-fixtures', '--video', join(EX, 'model.webm'), '--photo', join(EX, 'model.face.json')]), /is not a JPEG, PNG or WebP/);
  oneError(evalCli(['--no-fixtures', '--video', join(EX, 'model.webm'), '--video-ref', join(EX, 'photo.face.json'), '--photo', join(EX, 'photo.png')]),
    /reference .* has no "points" list/);
  const skipped = evalCli(['--no-fixtures']);
  assert.equal(skipped.code, 0, skipped.stderr);
  assert.match(skipped.stdout, /^eval: skipped: no --video given: nothing to measure/);
  const absent = evalCli([], { TALKFACE_FIXTURES: join(TMP, 'no-fixtures') });
  assert.equal(absent.code, 0, absent.stderr);
  assert.match(absent.stdout, /^eval: skipped: .*no-fixtures is absent and no --video given: nothing to measure/);
  const help = evalCli(['--help']);
  assert.equal(help.code, 0);
  assert.match(help.stdout, /--video-ref/);
});

test('eval of the built-in example: the fields are there and the values are sane', { skip, timeout: 300_000 }, () => {
  const out = join(TMP, 'results');
  const r = evalCli(['--no-fixtures', '--video', join(EX, 'model.webm'), '--video-ref', join(EX, 'model.tracks.json'),
    '--photo', join(EX, 'photo.png'), '--photo-ref', join(EX, 'photo.face.json'), '--modes', 'robust,guided,fixed',
    '--start', 'reference', '--frames', String(FRAMES), '--out', out]);
  assert.equal(r.code, 0, `eval failed:\n${r.stdout}\n${r.stderr}`);
  assert.match(r.stdout, /Tracking error against the reference landmarks/);
  assert.match(r.stdout, /^model +photo +robust +\d\.\d{3} /m, 'a transfer row for robust');
  const j = JSON.parse(readFileSync(join(out, 'latest.json'), 'utf8'));
  assert.equal(j.format, 'talkface.eval/1');
  assert.equal(j.frameLimit, FRAMES);
  assert.deepEqual(j.modes.requested, ['robust', 'guided', 'fixed']);
  assert.equal(j.start, 'reference');
  assert.equal(j.clips.length, 1);
  const clip = j.clips[0];
  assert.equal(clip.frames, FRAMES);
  assert.equal(clip.model.curve.length, FRAMES);
  // The synthetic face is a face to Face Mesh; its opening follows the exact one.
  assert.ok(clip.model.vsReference.pearson > 0.9, `model curve vs its exact opening: r = ${clip.model.vsReference.pearson}`);

  const track = Object.fromEntries(j.tracking.map((t) => [t.mode, t]));
  for (const mode of ['robust', 'guided', 'fixed']) {
    const t = track[mode];
    assert.equal(t.status, 'ok', `${mode}: ${t.error ?? t.status}`);
    assert.equal(t.frames, FRAMES);
    assert.deepEqual(Object.keys(t.points), ['8.4', '8.3', '8.1', '8.2', '2.2', '2.3', '8.9', '8.10', '2.1']);
    for (const s of Object.values(t.points)) {
      assert.ok(Number.isFinite(s.mean) && Number.isFinite(s.p95) && Number.isFinite(s.worst) && s.mean <= s.worst && s.p95 <= s.worst);
      assert.ok(Number.isInteger(s.worstFrame) && s.worstFrame >= 0 && s.worstFrame < FRAMES);
    }
    assert.ok(t.mean >= 0 && t.mean <= t.p95 + 1e-9 && t.p95 <= t.worst, `${mode}: mean ${t.mean}, p95 ${t.p95}, worst ${t.worst}`);
  }
  // The reference frame's points come from the reference: the tracker starts on them.
  assert.ok(track.robust.perFrameMean[0] < 1, `frame 0 is off by ${track.robust.perFrameMean[0]} px`);
  assert.ok(track.robust.mean < 4, `robust tracking mean ${track.robust.mean} px on the synthetic model`);
  // --mode reaches the page: the two modes track differently.
  assert.notDeepEqual(track.robust.perFrameMean, track.fixed.perFrameMean, 'robust and fixed gave the same tracks');
  // Guided: the detector's points reached the tracker (the synthetic face is a face to Face Mesh).
  assert.notDeepEqual(track.robust.perFrameMean, track.guided.perFrameMean, 'guided and robust gave the same tracks');
  assert.ok(track.guided.mean < 4, `guided tracking mean ${track.guided.mean} px on the synthetic model`);
  // Head motion: robust leaves the head alone; guided follows Face Mesh's rigid landmarks. The
  // example's head only sways (≤ 1.5 px), so the head found stays near the identity in scale and
  // rotation (Face Mesh's jitter: ±1.5 %, ±1°; its shift at the mouth, up to 5 px, the compositor
  // takes out anyway: scaling::head_shift).
  const h = (m) => track[m].head;
  assert.deepEqual([h('robust').scaleMin, h('robust').scaleMax, h('robust').shiftMax], [1, 1, 0]);
  assert.equal(h('guided').frames, FRAMES);
  assert.ok(h('guided').shiftMax > 0, 'guided mode took no head motion out: the rigid landmarks did not reach the tracker');
  assert.ok(h('guided').scaleMin > 0.97 && h('guided').scaleMax < 1.03 && h('guided').degMin > -2 && h('guided').degMax < 2,
    `guided head on a model whose head barely moves: ${JSON.stringify(h('guided'))}`);

  for (const mode of ['robust', 'guided', 'fixed']) {
    const t = j.transfer.find((x) => x.mode === mode);
    assert.equal(t.status, 'ok', `${mode}: ${t.error ?? t.status}`);
    assert.equal(t.frames, FRAMES);
    assert.equal(t.measuredFrames, FRAMES / j.step, 'the detector ran on every step-th frame');
    assert.equal(t.curve.length, FRAMES);
    assert.ok(Number.isFinite(t.pearson) && t.pearson >= -1 && t.pearson <= 1, `${mode}: r = ${t.pearson}`);
    assert.ok(Number.isFinite(t.pearsonHead) && t.pearsonHead >= -1 && t.pearsonHead <= 1, `${mode}: head-free r = ${t.pearsonHead}`);
    assert.ok(Number.isFinite(t.madRatio) && t.madRatio >= 0 && Number.isFinite(t.madPx), `${mode}: MAD ${t.madRatio}`);
    assert.ok(t.psnrMean > 30 && t.psnrMin > 30, `${mode}: PSNR outside the mouth ${t.psnrMean} dB (min ${t.psnrMin})`);
    assert.ok(t.psnrMin <= t.psnrMean);
    const b = t.box;
    assert.ok(b.x0 < b.x1 && b.y0 < b.y1 && b.x1 <= 512 && b.y1 <= 512, `box ${JSON.stringify(b)}`);
  }
  // The robust transfer follows the model's mouth (measured on the whole 133 frames: r = 0.93).
  const robust = j.transfer.find((x) => x.mode === 'robust');
  assert.ok(robust.pearson > 0.6, `robust transfer r = ${robust.pearson}`);

  const html = readFileSync(join(out, 'latest.html'), 'utf8');
  assert.match(html, /<svg /);
  assert.match(html, /robust/);
  assert.doesNotMatch(html, /<script|src="http|href="http/, 'self-contained, no scripts');
});
