// `npm run render` (scripts/render.sh → scripts/render.mjs): the headless batch mode.
// Input checks run without a browser; full renders drive the built page in headless Chromium and
// are checked with ffprobe. Needs ffmpeg/ffprobe (Debian's ffmpeg) and a Chromium; the parts
// that need one skip cleanly without it.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync, copyFileSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { POINT_NAMES, checkPhoto, checkVideo, checkPoints } from '../scripts/render-inputs.mjs';
import { findChrome } from '../scripts/render.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const EXAMPLE = join(ROOT, 'public/example');
const FIXTURES = resolve(ROOT, '../shared/fixtures');
const TMP = mkdtempSync(join(tmpdir(), 'talkface-render-test-'));
process.on('exit', () => rmSync(TMP, { recursive: true, force: true }));

const has = (cmd) => spawnSync('sh', ['-c', `command -v ${cmd}`]).status === 0;
const HAVE_FFMPEG = has('ffmpeg') && has('ffprobe');
let CHROME = null;
try {
  CHROME = findChrome();
} catch {
  CHROME = null;
}
const tmp = (name) => join(TMP, name);

function ffmpeg(...args) {
  const r = spawnSync('ffmpeg', ['-v', 'error', '-y', ...args], { encoding: 'utf8' });
  assert.equal(r.status, 0, `ffmpeg ${args.join(' ')}: ${r.stderr}`);
}

/** ffprobe's view: codecs, video frame count, durations. */
function probe(file) {
  const r = spawnSync('ffprobe', ['-v', 'error', '-count_frames', '-show_entries',
    'stream=codec_type,codec_name,nb_read_frames,width,height:format=duration', '-of', 'json', file], { encoding: 'utf8' });
  assert.equal(r.status, 0, `ffprobe ${file}: ${r.stderr}`);
  const j = JSON.parse(r.stdout);
  const v = j.streams.find((s) => s.codec_type === 'video');
  const a = j.streams.find((s) => s.codec_type === 'audio');
  return { video: v, audio: a, frames: v ? Number(v.nb_read_frames) : 0, duration: Number(j.format.duration) };
}

/** Runs the CLI. `viaNpm` goes through scripts/render.sh (builds what is missing), as `npm run render` does. */
function render(args, { viaNpm = false } = {}) {
  const cmd = viaNpm ? ['bash', [join(ROOT, 'scripts/render.sh'), ...args]] : [process.execPath, [join(ROOT, 'scripts/render.mjs'), ...args]];
  const r = spawnSync(cmd[0], cmd[1], { cwd: ROOT, encoding: 'utf8', timeout: 900_000 });
  return { code: r.status, stdout: r.stdout || '', stderr: r.stderr || '' };
}

/** Exactly one `render: error: …` line on stderr, matching `re`, and a non-zero exit. */
function assertOneClearError(r, re) {
  assert.notEqual(r.code, 0, `expected a failure, got exit 0\n${r.stdout}`);
  const lines = r.stderr.split('\n').filter((l) => l.trim() !== '');
  assert.equal(lines.length, 1, `expected one line on stderr, got:\n${r.stderr}`);
  assert.match(lines[0], /^render: error: /);
  assert.match(lines[0], re);
  assert.doesNotMatch(lines[0], /\bat .*:\d+:\d+/, 'no stack trace');
}

/** Ready-made inputs (made once, lazily). */
const inputs = {};
function make() {
  if (inputs.done) return inputs;
  const P = (n) => join(EXAMPLE, n);
  inputs.photo = P('photo.png');
  inputs.photoPoints = P('photo.face.json');
  inputs.videoPoints = P('model.face.json');
  // A 2 s H.264 + AAC (sine tone) clip from the example's video model: frame 0 is the model's
  // frame 0, so model.face.json fits it.
  inputs.clip = tmp('clip.mp4');
  ffmpeg('-i', P('model.webm'), '-f', 'lavfi', '-i', 'sine=frequency=330:sample_rate=48000', '-map', '0:v', '-map', '1:a',
    '-t', '2', '-c:v', 'libx264', '-pix_fmt', 'yuv420p', '-preset', 'veryfast', '-c:a', 'aac', '-b:a', '64k', inputs.clip);
  inputs.silentClip = tmp('silent.webm');
  ffmpeg('-i', P('model.webm'), '-t', '1.2', '-an', '-c:v', 'libvpx', '-b:v', '600k', '-deadline', 'realtime', inputs.silentClip);
  inputs.textJpg = tmp('notes.jpg');
  writeFileSync(inputs.textJpg, 'these are my notes, not a photo\n');
  const whole = readFileSync(inputs.clip);
  inputs.truncated = tmp('truncated.mp4');
  writeFileSync(inputs.truncated, whole.subarray(0, Math.floor(whole.length / 2)));
  inputs.huge = tmp('huge.png');
  ffmpeg('-f', 'lavfi', '-i', 'color=c=0x8899aa:s=6000x6000', '-frames:v', '1', inputs.huge);
  // Pictures without a face: a plain gradient photo, and a gradient clip with a tone.
  inputs.noFacePhoto = tmp('gradient.png');
  ffmpeg('-f', 'lavfi', '-i', 'gradients=s=480x360:c0=0x2a6644:c1=0xffdd44:n=2', '-frames:v', '1', '-pix_fmt', 'rgb24', inputs.noFacePhoto);
  inputs.noFaceClip = tmp('gradient.webm');
  ffmpeg('-f', 'lavfi', '-i', 'gradients=s=320x240:c0=0x2a6644:c1=0xffdd44:n=2:r=25', '-f', 'lavfi', '-i', 'sine=frequency=330:sample_rate=48000',
    '-t', '1', '-pix_fmt', 'yuv420p', '-c:v', 'libvpx', '-b:v', '300k', '-deadline', 'realtime', '-c:a', 'libopus', inputs.noFaceClip);
  inputs.otherPoints = tmp('other.face.json');
  const pts = JSON.parse(readFileSync(inputs.photoPoints, 'utf8'));
  writeFileSync(inputs.otherPoints, JSON.stringify({ ...pts, width: 640, height: 480 }));
  inputs.done = true;
  return inputs;
}

const base = (i, over = {}) => {
  const o = { '--photo': i.photo, '--video': i.clip, '--photo-points': i.photoPoints, '--video-points': i.videoPoints, '--out': tmp('out.webm'), ...over };
  return Object.entries(o).filter(([, v]) => v !== null).flat();
};

// ---------------------------------------------------------------------------------------------

test('the CLI takes the 26 point names from the built engine', () => {
  assert.ok(POINT_NAMES, 'the engine is built (bash scripts/build-wasm.sh)');
  assert.equal(new Set(POINT_NAMES).size, 26);
  const bad = tmp('bad-name.face.json');
  writeFileSync(bad, JSON.stringify({ format: 'talkface.face/1', width: 10, height: 10, points: { 'no.such': [1, 2] } }));
  assert.throws(() => checkPoints(bad, 'photo', null, 'x'), /unknown point name no\.such/);
});

test('the built-in example is complete and consistent', () => {
  const photo = checkPhoto(join(EXAMPLE, 'photo.png'));
  assert.deepEqual([photo.format, photo.width, photo.height], ['PNG', 512, 512]);
  const video = checkVideo(join(EXAMPLE, 'model.webm'));
  assert.equal(video.videoCodec, 'VP9');
  assert.equal(video.hasAudio, true);
  assert.ok(statSync(join(EXAMPLE, 'model.webm')).size < 1024 * 1024, 'model.webm under 1 MB');
  for (const [file, media] of [['photo.face.json', photo], ['model.face.json', video]]) {
    const p = checkPoints(join(EXAMPLE, file), 'photo', media, file);
    assert.deepEqual(Object.keys(p.points).sort(), [...POINT_NAMES].sort(), `${file} has all 26 points`);
    const q = p.points;
    // The order the model's doc comment describes: corners outside, lips stacked, chin below, nose above.
    assert.ok(q['8.4'][0] < q['8.1'][0] && q['8.1'][0] < q['8.3'][0], `${file}: corners around the mid-line`);
    assert.ok(q['9.15'][1] < q['8.1'][1] && q['8.1'][1] < q['2.2'][1] && q['2.2'][1] <= q['2.3'][1]
      && q['2.3'][1] < q['8.2'][1] && q['8.2'][1] < q['2.1'][1], `${file}: nose, lips and chin stacked`);
    assert.ok(q['10.8'][0] < q['8.4'][0] && q['10.7'][0] > q['8.3'][0], `${file}: cheeks outside the corners`);
  }
  const tracks = JSON.parse(readFileSync(join(EXAMPLE, 'model.tracks.json'), 'utf8'));
  assert.deepEqual(tracks.points, POINT_NAMES);
  if (HAVE_FFMPEG) assert.equal(tracks.frames.length, probe(join(EXAMPLE, 'model.webm')).frames);
  const m0 = JSON.parse(readFileSync(join(EXAMPLE, 'model.face.json'), 'utf8')).points;
  assert.deepEqual(tracks.frames[0], POINT_NAMES.map((n) => m0[n]), 'frame 0 of the ground truth is model.face.json');
});

test('bad arguments: one clear line, exit 2', () => {
  const r1 = render([]);
  assertOneClearError(r1, /--photo is required/);
  assert.equal(r1.code, 2);
  assertOneClearError(render(['--photo', 'a.png', '--video', 'b.mp4', '--out', 'o.webm', '--frobnicate']), /unknown argument "--frobnicate"/);
  assertOneClearError(render(['--photo', 'a.png', '--video', 'b.mp4', '--out']), /--out needs a value/);
  assertOneClearError(render(['--photo', 'a.png', '--video', 'b.mp4', '--out', 'o.webm', '--mode', 'sideways']), /--mode must be one of robust, guided, stabilized, thesis, fixed/);
  const help = render(['--help']);
  assert.equal(help.code, 0);
  assert.match(help.stdout, /--photo-points/);
  assert.match(help.stdout, /--mode MODE/);
});

test('bad inputs are refused before any browser starts, with one clear line each', { skip: !HAVE_FFMPEG && 'ffmpeg is not installed' }, () => {
  const i = make();
  const cases = [
    ['a text file renamed .jpg', { '--photo': i.textJpg }, /photo .*notes\.jpg is not a JPEG, PNG or WebP image \(it is a text file\)/],
    ['a truncated mp4', { '--video': i.truncated }, /video .*truncated\.mp4 is truncated/],
    ['a missing photo', { '--photo': tmp('nope.jpg') }, /photo .*nope\.jpg does not exist/],
    ['a missing video', { '--video': tmp('nope.mp4') }, /video .*nope\.mp4 does not exist/],
    ['a photo as the video', { '--video': i.photo }, /is not an MP4 or WebM video \(it is a PNG image\)/],
    ['points from another image', { '--photo-points': i.otherPoints }, /was made for a 640×480 image, but photo photo\.png is 512×512/],
    ['video points for another size', { '--video-points': i.photoPoints }, /was made for a 512×512 image, but video clip\.mp4 is 480×480/],
    ['a 6000×6000 photo', { '--photo': i.huge }, /is 6000×6000: at most 4096×4096 pixels/],
    ['points that are not JSON', { '--photo-points': i.textJpg }, /photo points file .* is not valid JSON/],
    ['an output folder that does not exist', { '--out': tmp('no/such/dir/out.webm') }, /the folder .* does not exist/],
  ];
  for (const [what, over, re] of cases) {
    // --chrome points nowhere: had the checks let the input through, this would fail differently.
    const r = render([...base(i, over), '--chrome', tmp('no-such-browser')]);
    assertOneClearError(r, re);
    assert.equal(r.code, 2, what);
    assert.doesNotMatch(r.stdout, /\[render\] page /, `${what}: no page was started`);
  }
  // --check: inputs only.
  const ok = render([...base(i), '--check']);
  assert.equal(ok.code, 0, ok.stderr);
  assert.match(ok.stdout, /inputs look fine: photo 512×512 PNG, video 480×480 MP4 H\.264 with audio/);
  // Point files are optional (automatic placement).
  const auto = render([...base(i, { '--photo-points': null, '--video-points': null }), '--check']);
  assert.equal(auto.code, 0, auto.stderr);
  assert.match(auto.stdout, /inputs look fine/);
});

test('a JPEG turned by its EXIF orientation is measured as the browser shows it', { skip: !HAVE_FFMPEG && 'ffmpeg is not installed' }, () => {
  const plain = tmp('wide.jpg');
  ffmpeg('-f', 'lavfi', '-i', 'color=c=0x8899aa:s=320x200', '-frames:v', '1', plain);
  // An APP1 Exif block with IFD0 holding only Orientation = 6 (turn 90° clockwise), big-endian.
  const tiff = Buffer.from('4d4d002a00000008000101120003000000010006000000000000', 'hex');
  const app1 = Buffer.concat([Buffer.from('Exif\0\0', 'latin1'), tiff]);
  const len = Buffer.alloc(2);
  len.writeUInt16BE(app1.length + 2);
  const jpg = readFileSync(plain);
  const turned = tmp('turned.jpg');
  writeFileSync(turned, Buffer.concat([jpg.subarray(0, 2), Buffer.from([0xff, 0xe1]), len, app1, jpg.subarray(2)]));
  assert.deepEqual([checkPhoto(plain).width, checkPhoto(plain).height], [320, 200]);
  assert.deepEqual([checkPhoto(turned).width, checkPhoto(turned).height], [200, 320]);
});

/** Mean distance (px) allowed between the automatically placed points of the example model's first
 * frame and its hand-placed model.face.json (measured: see the test's log line). */
const AUTO_FRAME_PX = 3;

const browserSkip = !HAVE_FFMPEG ? 'ffmpeg is not installed' : !CHROME ? 'no Chromium found' : false;

test('renders a synthetic clip with audio into a VP8/VP9 + Opus WebM of the same length', { skip: browserSkip }, () => {
  const i = make();
  const out = tmp('talking.webm');
  const tracks = tmp('talking.tracks.json');
  const r = render(base(i, { '--out': out, '--tracks': tracks }), { viaNpm: true });
  assert.equal(r.code, 0, `render failed:\n${r.stdout}\n${r.stderr}`);
  assert.match(r.stdout, /\[render\] tracking +\d+% \(\d+\/50\)/, 'progress lines');
  assert.match(r.stdout, /\[render\] wrote .*talking\.webm/);
  const src = probe(i.clip);
  const got = probe(out);
  assert.ok(['vp8', 'vp9'].includes(got.video.codec_name), got.video.codec_name);
  assert.equal(got.audio?.codec_name, 'opus', 'Opus audio');
  assert.equal([got.video.width, got.video.height].join('×'), '512×512', 'the photo\'s size');
  assert.ok(Math.abs(got.frames - src.frames) <= 1, `frames ${got.frames} vs ${src.frames}`);
  assert.ok(Math.abs(got.duration - src.duration) <= 1 / 25 + 0.03, `duration ${got.duration} vs ${src.duration}`);
  const t = JSON.parse(readFileSync(tracks, 'utf8'));
  assert.deepEqual(t.points, POINT_NAMES);
  assert.equal(t.frames.length, src.frames);
  assert.ok(t.frames.every((f) => f.length === 26 && f.every(([x, y]) => Number.isFinite(x) && Number.isFinite(y))));
});

test('a page that answers late (its main thread blocked 3 s) is waited for, not given up on', { skip: browserSkip }, async () => {
  const i = make();
  const out = tmp('late.webm');
  const { parseArgs, render: renderIn } = await import('../scripts/render.mjs');
  // Blocks the page's main thread for 3 s right after the photo points file is given, once: the
  // page's message comes after the CLI's first 2 s wait, and giving the file again repeats it.
  const blockOnce = () => {
    let blocked = false;
    document.addEventListener('change', (e) => {
      if (blocked || e.target.id !== 'photo-points-input') return;
      blocked = true;
      setTimeout(() => {
        for (const t = performance.now(); performance.now() - t < 3000;);
      });
    }, true);
  };
  const lines = [];
  await renderIn({ ...parseArgs(base(i, { '--out': out })), initScript: blockOnce }, (l) => lines.push(l));
  assert.ok(lines.some((l) => /^exported in/.test(l)), lines.join('\n'));
  const got = probe(out);
  assert.equal(got.audio?.codec_name, 'opus');
  assert.ok(got.frames > 0);
});

test('a video model without audio gives a silent WebM, and says so', { skip: browserSkip }, () => {
  const i = make();
  const out = tmp('silent-out.webm');
  const r = render(base(i, { '--video': i.silentClip, '--out': out }));
  assert.equal(r.code, 0, `render failed:\n${r.stdout}\n${r.stderr}`);
  assert.match(r.stdout, /no audio: the WebM is silent/);
  const got = probe(out);
  assert.ok(['vp8', 'vp9'].includes(got.video.codec_name));
  assert.ok(!got.audio, 'no audio stream');
  assert.ok(Math.abs(got.frames - probe(i.silentClip).frames) <= 1);
});

test('without point files the points are placed automatically; no face gives one clear line', { skip: browserSkip }, () => {
  const i = make();
  // A photo with a face: the fixtures' frontal photo when present, else the example's photo; the
  // video model is the example's (a synthetic face), whose first frame has hand-placed points.
  const fixturePhoto = join(FIXTURES, 'photos/woman-frontal.jpg');
  const photo = existsSync(fixturePhoto) ? fixturePhoto : i.photo;
  const out = tmp('auto.webm');
  const tracks = tmp('auto.tracks.json');
  const r = render(['--photo', photo, '--video', i.clip, '--out', out, '--tracks', tracks]);
  assert.equal(r.code, 0, `render failed:\n${r.stdout}\n${r.stderr}`);
  assert.match(r.stdout, /\[render\] photo: 26 points placed automatically/);
  assert.match(r.stdout, /\[render\] reference frame: 26 points placed automatically/);
  const got = probe(out);
  assert.ok(['vp8', 'vp9'].includes(got.video.codec_name));
  assert.equal(got.audio?.codec_name, 'opus');
  assert.ok(Math.abs(got.frames - probe(i.clip).frames) <= 1, `frames ${got.frames}`);
  // The reference frame's points, as placed: near the hand-placed ones of model.face.json.
  const t = JSON.parse(readFileSync(tracks, 'utf8'));
  const hand = JSON.parse(readFileSync(i.videoPoints, 'utf8')).points;
  // The named points of the fixtures' references (well defined on any face; the cheek points are not).
  const named = ['8.4', '8.3', '8.1', '8.2', '2.2', '2.3', '8.9', '8.10', '2.1'];
  const errs = named.map((n) => {
    const k = t.points.indexOf(n);
    return Math.hypot(t.frames[0][k][0] - hand[n][0], t.frames[0][k][1] - hand[n][1]);
  });
  const mean = errs.reduce((a, b) => a + b, 0) / errs.length;
  console.log(`render auto placement: reference frame ${mean.toFixed(2)} px mean from model.face.json over ${named.length} points (worst ${Math.max(...errs).toFixed(2)} px)`);
  assert.ok(mean <= AUTO_FRAME_PX, `reference frame points ${mean.toFixed(2)} px from model.face.json on average`);

  // No face in the photo, then none in the video model's first frame: one line each, exit 2.
  const noPhoto = render(['--photo', i.noFacePhoto, '--video', i.clip, '--out', tmp('none.webm')]);
  assertOneClearError(noPhoto, /no face found in .*gradient\.png: give --photo-points/);
  assert.equal(noPhoto.code, 2);
  assert.ok(!existsSync(tmp('none.webm')), 'no output written');
  const noFrame = render(['--photo', i.photo, '--photo-points', i.photoPoints, '--video', i.noFaceClip, '--out', tmp('none.webm')]);
  assertOneClearError(noFrame, /no face found in the first frame of .*gradient\.webm: give --video-points/);
  assert.equal(noFrame.code, 2);
});

test('bad inputs that only the page sees still give one clear line (checks skipped)', { skip: browserSkip }, () => {
  const i = make();
  const cases = [
    ['a text file renamed .jpg', { '--photo': i.textJpg }, /notes\.jpg.*not an image/i],
    ['a truncated mp4', { '--video': i.truncated }, /truncated\.mp4/],
    ['points from another image', { '--photo-points': i.otherPoints }, /640×480/],
  ];
  for (const [what, over, re] of cases) {
    const r = render([...base(i, over), '--skip-checks', '--timeout', '120']);
    assertOneClearError(r, re);
    assert.equal(r.code, 2, `${what}: ${r.stderr}`);
    assert.match(r.stdout, /\[render\] page /, `${what}: the page was used`);
  }
});

test('renders the d18 fixture onto woman-frontal.jpg (points from the reference)', {
  skip: browserSkip || (!existsSync(join(FIXTURES, 'video-models/d18.mp4')) && '../shared/fixtures is absent'),
}, () => {
  const ref = (n) => JSON.parse(readFileSync(join(FIXTURES, 'reference', n), 'utf8'));
  const wf = ref('woman-frontal.json');
  const d18 = ref('d18.json');
  const photoPoints = tmp('woman.face.json');
  writeFileSync(photoPoints, JSON.stringify({ format: 'talkface.face/1', width: wf.width, height: wf.height, points: wf.points }));
  const videoPoints = tmp('d18.face.json');
  const frame0 = Object.fromEntries(d18.points.map((n, k) => [n, d18.frames[0][k]]));
  writeFileSync(videoPoints, JSON.stringify({ format: 'talkface.face/1', width: d18.width, height: d18.height, points: frame0 }));
  const photo = tmp('woman-frontal.jpg');
  copyFileSync(join(FIXTURES, 'photos/woman-frontal.jpg'), photo);
  const out = tmp('woman-talking.webm');
  const r = render(['--photo', photo, '--photo-points', photoPoints, '--video', join(FIXTURES, 'video-models/d18.mp4'),
    '--video-points', videoPoints, '--out', out, '--tracks', tmp('d18.tracks.json')]);
  assert.equal(r.code, 0, `render failed:\n${r.stdout}\n${r.stderr}`);
  const got = probe(out);
  assert.ok(['vp8', 'vp9'].includes(got.video.codec_name));
  assert.equal(got.audio?.codec_name, 'opus');
  assert.ok(Math.abs(got.frames - d18.n_frames) <= 1, `frames ${got.frames} vs ${d18.n_frames}`);
  assert.ok(Math.abs(got.duration - d18.n_frames / d18.fps) <= 1 / d18.fps + 0.03, `duration ${got.duration}`);
  const t = JSON.parse(readFileSync(tmp('d18.tracks.json'), 'utf8'));
  assert.equal(t.frames.length, d18.n_frames);
});
