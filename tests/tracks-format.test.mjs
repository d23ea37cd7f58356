// The tracks JSON (web/src/points/tracks-format.ts) and the key frames (keyframes.ts, confidence.ts)
// as pure functions, in Node: a document written from tracks reads back to the same tracks and keys;
// a file for another clip, of another format or with broken fields is refused with its reason; the
// frames that re-track after a key change and how their output merges; the doubtful-frame jumps.
import assert from 'node:assert/strict';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { after, before, test } from 'node:test';
import { build } from 'vite';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..');
let dir;
let fmt;
let kf;
let conf;

before(async () => {
  dir = mkdtempSync(join(tmpdir(), 'talkface-tracks-'));
  const src = (f) => join(root, 'web/src/points', f);
  await build({
    configFile: false, logLevel: 'warn', publicDir: false,
    build: {
      lib: { entry: { format: src('tracks-format.ts'), keyframes: src('keyframes.ts'), confidence: src('confidence.ts') }, formats: ['es'] },
      outDir: dir, emptyOutDir: true, minify: false,
    },
  });
  const load = (name) => import(pathToFileURL(join(dir, `${name}.js`)).href);
  [fmt, kf, conf] = await Promise.all([load('format'), load('keyframes'), load('confidence')]);
});
after(() => dir && rmSync(dir, { recursive: true, force: true }));

const NAMES = Array.from({ length: 26 }, (_, k) => `p${k}`);
const CLIP = { width: 512, height: 512, frameCount: 5, fps: 25 };

/** Tracks of `n` frames whose every number says which frame and slot it is. */
function tracks(n, extra = {}) {
  return {
    points: Float32Array.from({ length: n * 52 }, (_, i) => 100 + Math.floor(i / 52) + (i % 52) / 4),
    head: Float32Array.from({ length: n * 4 }, (_, i) => (i % 4 === 0 ? 1 : 0)),
    states: Uint8Array.from({ length: n }, (_, i) => i % 2),
    closed: Uint8Array.from({ length: n }, (_, i) => i % 8),
    changed: new Uint8Array(n),
    mw0: Float32Array.from({ length: n }, (_, i) => 40 + i),
    mh0: Float32Array.from({ length: n }, (_, i) => 10 + i),
    decoded: n, mode: 'robust', guidedFrames: 0, guideRejected: 0, headFollowed: false,
    ...extra,
  };
}
const frame = (t, i) => t.points.slice(i * 52, i * 52 + 52);

test('a document reads back to the same tracks, reference frame and keys', () => {
  const t = tracks(5, { confidence: Float32Array.of(1, 0.25, NaN, 0.75, 0.5) });
  const key = { index: 3, points: frame(t, 3).map((v) => v + 2) };
  const keys = [{ index: 1, points: frame(t, 1) }, key];
  const doc = fmt.tracksDocument(t, NAMES, CLIP, 1, keys);
  assert.equal(doc.format, 'talkface.tracks/1');
  assert.deepEqual([doc.width, doc.height, doc.frameCount, doc.fps, doc.referenceFrame], [512, 512, 5, 25, 1]);
  assert.deepEqual(doc.confidence, [1, 0.25, null, 0.75, 0.5]);
  assert.deepEqual(doc.keyframes.map((k) => k.frame), [1, 3]);
  const back = fmt.parseTracksFile(JSON.stringify(doc), NAMES, CLIP);
  assert.equal(back.refIndex, 1);
  assert.deepEqual(back.keys.map((k) => k.index), [1, 3]);
  assert.deepEqual(Array.from(back.keys[1].points), Array.from(key.points));
  for (const f of ['points', 'head', 'states', 'closed', 'mw0', 'mh0']) assert.deepEqual(Array.from(back.tracks[f]), Array.from(t[f]), f);
  assert.deepEqual(Array.from(back.tracks.confidence), [1, 0.25, NaN, 0.75, 0.5]);
  assert.equal(doc.faceFound, undefined, 'robust tracks carry no face flags');
  // Guided tracks carry the detector's face flags, and read back with them.
  const g = tracks(5, { mode: 'guided', found: Uint8Array.of(1, 1, 0, 0, 1) });
  const gdoc = fmt.tracksDocument(g, NAMES, CLIP, 1, keys);
  assert.deepEqual(gdoc.faceFound, [1, 1, 0, 0, 1]);
  assert.deepEqual(Array.from(fmt.parseTracksFile(JSON.stringify(gdoc), NAMES, CLIP).tracks.found), [1, 1, 0, 0, 1]);
  assert.throws(() => fmt.parseTracksFile(JSON.stringify({ ...gdoc, faceFound: [1, 1, 2, 0, 1] }), NAMES, CLIP), /0 or 1/);
  // The file's point order need not be the engine's.
  const shuffled = { ...doc, points: [...doc.points].reverse(), frames: doc.frames.map((f) => [...f].reverse()), keyframes: [] };
  const again = fmt.parseTracksFile(JSON.stringify(shuffled), NAMES, CLIP);
  assert.deepEqual(Array.from(again.tracks.points), Array.from(t.points));
  assert.deepEqual(again.keys.map((k) => k.index), [1], 'no keys listed: the reference frame is the key');
});

test('a file for another clip, of another format or with broken fields is refused with its reason', () => {
  const doc = fmt.tracksDocument(tracks(5), NAMES, CLIP, 0, []);
  const refused = (patch, re, clip = CLIP) =>
    assert.throws(() => fmt.parseTracksFile(JSON.stringify({ ...doc, ...patch }), NAMES, clip), (e) => e instanceof fmt.TracksFileError && re.test(e.message), JSON.stringify(Object.keys(patch)));
  refused({}, /another clip: 512×512 with 5 frames, but this video model is 512×480 with 5 frames/, { ...CLIP, height: 480 });
  refused({}, /another clip: 512×512 with 5 frames, but this video model is 512×512 with 6 frames/, { ...CLIP, frameCount: 6 });
  refused({ format: 'talkface.face/1' }, /not a talkface tracks file \(its "format" is "talkface\.face\/1"/);
  refused({ format: undefined }, /"format" is null/);
  refused({ mode: 'magic' }, /"mode" "magic" is not a tracking mode/);
  refused({ referenceFrame: 5 }, /"referenceFrame" must be a frame from 0 to 4/);
  refused({ head: doc.head.slice(1) }, /"head" must give 5 frames/);
  refused({ states: ['opening', 'x', 'opening', 'opening', 'opening'] }, /"states"\[1\] must be "opening" or "closing"/);
  refused({ mw0: [1, 2, 3, 4, 'x'] }, /"mw0" has a value that is not a number at 4/);
  refused({ confidence: [0, 0, 0, 0, 2] }, /between 0 and 1/);
  refused({ points: NAMES.slice(0, 25).concat('zz') }, /no point p25/);
  refused({ frames: doc.frames.map((f, i) => (i === 2 ? f.slice(1) : f)) }, /Frame 2 must have 26 points/);
  refused({ frames: doc.frames.map((f, i) => (i === 4 ? [[5000, 1], ...f.slice(1)] : f)) }, /Frame 4: point 1 \(5000, 1\) is far outside/);
  refused({ keyframes: [{ frame: 9, points: doc.frames[0] }] }, /keyframes\[0\]: "frame" must be a frame from 0 to 4/);
  refused({ keyframes: [{ frame: 2, points: doc.frames[0] }, { frame: 2, points: doc.frames[0] }] }, /frame 2 is listed twice/);
  assert.throws(() => fmt.parseTracksFile('{"frames": [', NAMES, CLIP), /not JSON/);
});

test('the frames that re-track after a key change run from the key before to the key after', () => {
  const k = (...ix) => ix.map((index) => ({ index, points: new Float32Array(52).fill(index) }));
  assert.deepEqual(kf.retrackRange(k(0, 40, 90), [40], 100), [0, 90]);
  assert.deepEqual(kf.retrackRange(k(10, 40), [40], 100), [10, 100]);
  assert.deepEqual(kf.retrackRange(k(50), [20], 100), [0, 50], 'a key deleted before the reference frame');
  assert.deepEqual(kf.retrackRange(k(0, 30, 60, 90), [30, 60], 100), [0, 90], 'a key moved from 30 to 60');
  assert.equal(kf.retrackRange(k(0), [], 100), null);
  const before = k(0, 40);
  assert.deepEqual(kf.changedFrames(before, kf.setKey(before, 40, new Float32Array(52).fill(7))), [40]);
  assert.deepEqual(kf.changedFrames(before, kf.moveKey(before, 40, 60)), [40, 60]);
  assert.deepEqual(kf.changedFrames(before, kf.removeKey(before, 0)), [0]);
  assert.deepEqual(kf.changedFrames(before, kf.setKey(before, 40, before[1].points)), []);
  assert.deepEqual(kf.moveKey(before, 40, 60).map((x) => [x.index, x.points[0]]), [[0, 0], [60, 40]]);
});

test('a re-track merges only its range, keeps frames it left NaN, and writes the keys', () => {
  const n = 6;
  const old = tracks(n, { confidence: new Float32Array(n).fill(0.9) });
  const fresh = tracks(n, { confidence: new Float32Array(n).fill(0.3) });
  fresh.points = fresh.points.map((v) => v + 1000);
  fresh.points.fill(NaN, 3 * 52, 4 * 52); // the worker left frame 3 untracked
  const key = { index: 2, points: new Float32Array(52).fill(7) };
  const m = kf.mergeTracks(old, fresh, [1, 5], [key]);
  for (let i = 0; i < n; i++) {
    const want = i === 2 ? key.points : i === 1 || i === 4 ? frame(fresh, i) : frame(old, i);
    assert.deepEqual(Array.from(frame(m, i)), Array.from(want), `frame ${i}`);
  }
  assert.deepEqual(Array.from(m.confidence), [0.9, 0.3, 1, 0.9, 0.3, 0.9].map(Math.fround));
  assert.notEqual(m.points, old.points, 'the old tracks are not changed');
  assert.equal(old.points[2 * 52], frame(tracks(n), 2)[0]);
  // A tracker that ignores the range and gives no confidence: only [1, 5) is taken, its confidence unknown.
  const plain = tracks(n);
  plain.points = plain.points.map((v) => v - 50);
  const m2 = kf.mergeTracks(old, plain, [1, 5], [key]);
  assert.deepEqual(Array.from(frame(m2, 0)), Array.from(frame(old, 0)));
  assert.deepEqual(Array.from(frame(m2, 5)), Array.from(frame(old, 5)));
  assert.deepEqual(Array.from(frame(m2, 3)), Array.from(frame(plain, 3)));
  assert.deepEqual(Array.from(m2.confidence).map((v) => (Number.isNaN(v) ? null : v)), [0.9, null, 1, null, null, 0.9].map((v) => (v === null ? null : Math.fround(v))));
  // No tracks yet: all frames from the output, keys on top.
  const m3 = kf.mergeTracks(null, plain, [0, n], [key]);
  assert.deepEqual(Array.from(frame(m3, 4)), Array.from(frame(plain, 4)));
  assert.deepEqual(Array.from(frame(m3, 2)), Array.from(key.points));
});

test('n / Shift+N: the next and previous doubtful frame, a run counted once, wrapping around', () => {
  const c = Float32Array.from([0.9, 0.2, 0.2, 0.9, 0.9, 0.1, 0.9, NaN], (v) => v);
  conf.setLowConfidence(0.5);
  assert.equal(conf.nextDoubtful(c, 0, 1), 1);
  assert.equal(conf.nextDoubtful(c, 1, 1), 5, 'the rest of the run is skipped');
  assert.equal(conf.nextDoubtful(c, 5, 1), 1, 'wraps around');
  assert.equal(conf.nextDoubtful(c, 5, -1), 1);
  assert.equal(conf.nextDoubtful(c, 4, -1), 1, 'the start of the run before');
  assert.equal(conf.nextDoubtful(c, 1, -1), 5, 'wraps around backwards');
  assert.equal(conf.nextDoubtful(new Float32Array(4).fill(0.9), 0, 1), -1);
  assert.equal(conf.nextDoubtful(undefined, 0, 1), -1);
  assert.deepEqual(conf.doubtfulRuns(c), [[1, 2], [5, 5]]);
});
