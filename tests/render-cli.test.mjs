// `npm run render` (scripts/render.sh → scripts/render.mjs): the headless batch mode.
// Missing files are refused without a browser; everything else is the page's to judge, so the
// CLI's answer on an input is the page's (checked here against the page driven directly). Full
// renders drive the built page in headless Chromium and are checked with ffprobe. Needs
// ffmpeg/ffprobe (Debian's ffmpeg) and a Chromium; the parts that need one skip cleanly without it.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync, copyFileSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { findChrome, launch, startPreview } from '../scripts/lib/browser.mjs';
import { enginePointModel } from '../scripts/engine-node.mjs';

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

/** The engine's 26 point names, in its order, from the built engine's `pointModel()`. */
const POINT_NAMES = (await enginePointModel())?.names ?? [];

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

test('the built-in example is complete and consistent', { skip: !HAVE_FFMPEG && 'ffmpeg is not installed' }, () => {
  assert.equal(POINT_NAMES.length, 26, 'the engine is built and names 26 points');
  const photo = probe(join(EXAMPLE, 'photo.png')).video;
  assert.deepEqual([photo.codec_name, photo.width, photo.height], ['png', 512, 512]);
  const model = probe(join(EXAMPLE, 'model.webm'));
  assert.equal(model.video.codec_name, 'vp9');
  assert.ok(model.audio, 'the model has audio');
  assert.ok(statSync(join(EXAMPLE, 'model.webm')).size < 1024 * 1024, 'model.webm under 1 MB');
  for (const [file, media] of [['photo.face.json', photo], ['model.face.json', model.video]]) {
    const p = JSON.parse(readFileSync(join(EXAMPLE, file), 'utf8'));
    assert.deepEqual([p.format, p.width, p.height], ['talkface.face/1', media.width, media.height], `${file} fits its image`);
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
  assert.equal(tracks.frames.length, model.frames);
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

test('missing files are refused before any browser starts, with one clear line each', () => {
  const i = { photo: join(EXAMPLE, 'photo.png'), clip: join(EXAMPLE, 'model.webm'), photoPoints: join(EXAMPLE, 'photo.face.json'), videoPoints: join(EXAMPLE, 'model.face.json') };
  const empty = tmp('empty.png');
  writeFileSync(empty, '');
  const cases = [
    ['a missing photo', { '--photo': tmp('nope.jpg') }, /photo .*nope\.jpg does not exist/],
    ['a missing video', { '--video': tmp('nope.mp4') }, /video .*nope\.mp4 does not exist/],
    ['an empty photo', { '--photo': empty }, /photo .*empty\.png is empty/],
    ['a folder as points', { '--photo-points': TMP }, /photo points file .* is a folder/],
    ['an output folder that does not exist', { '--out': tmp('no/such/dir/out.webm') }, /the folder .* does not exist/],
    ['an output that is not .webm', { '--out': tmp('out.mp4') }, /must end in \.webm/],
  ];
  for (const [what, over, re] of cases) {
    // --chrome points nowhere: had the checks let the input through, this would fail differently.
    const r = render([...base(i, over), '--chrome', tmp('no-such-browser')]);
    assertOneClearError(r, re);
    assert.equal(r.code, 2, what);
    assert.doesNotMatch(r.stdout, /\[render\] page /, `${what}: no page was started`);
  }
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

test('--tracks-in: reviewed tracks are used instead of tracking; tracks for another clip are refused, exit 2', { skip: browserSkip }, () => {
  const i = make();
  const first = tmp('first.tracks.json');
  const r0 = render(base(i, { '--out': tmp('first.webm'), '--tracks': first, '--mode': 'robust' }));
  assert.equal(r0.code, 0, r0.stderr);
  const t = JSON.parse(readFileSync(first, 'utf8'));
  assert.equal(t.format, 'talkface.tracks/1');
  // Reviewed: frame 30 made a key, its points 2 px lower.
  const key = t.frames[30].map(([x, y]) => [x, y + 2]);
  const reviewed = tmp('reviewed.tracks.json');
  writeFileSync(reviewed, JSON.stringify({ ...t, frames: t.frames.map((f, k) => (k === 30 ? key : f)), keyframes: [...t.keyframes, { frame: 30, points: key }] }));
  const again = tmp('again.tracks.json');
  const r = render([...base(i, { '--out': tmp('reviewed.webm'), '--tracks': again }), '--tracks-in', reviewed]);
  assert.equal(r.code, 0, r.stderr);
  assert.match(r.stdout, /\[render\] tracks from reviewed\.tracks\.json: no tracking/);
  assert.doesNotMatch(r.stdout, /\[render\] tracking/, 'nothing tracked');
  const back = JSON.parse(readFileSync(again, 'utf8'));
  assert.deepEqual(back.frames[30], key);
  assert.deepEqual(back.keyframes.map((k) => k.frame), [0, 30]);
  assert.ok(Math.abs(probe(tmp('reviewed.webm')).frames - 50) <= 1);
  // Tracks of another clip (one frame fewer): the page's refusal, one line.
  const short = tmp('short.tracks.json');
  writeFileSync(short, JSON.stringify({ ...t, frames: t.frames.slice(1) }));
  const bad = render([...base(i), '--tracks-in', short, '--check']);
  assertOneClearError(bad, /short\.tracks\.json: These tracks are for another clip: 480×480 with 49 frames, but this video model is 480×480 with 50 frames/);
  assert.equal(bad.code, 2);
  assertOneClearError(render([...base(i), '--tracks-in', tmp('none.json')]), /tracks file .*none\.json does not exist/);
  assertOneClearError(render([...base(i), '--tracks-in', reviewed, '--mode', 'robust']), /--mode and --tracks-in do not go together/);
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

test('bad inputs: the page refuses them, and the CLI says so in one line, exit 2', { skip: browserSkip }, () => {
  const i = make();
  const cases = [
    ['a text file renamed .jpg', { '--photo': i.textJpg }, /notes\.jpg.*not an image/i],
    ['a truncated mp4', { '--video': i.truncated }, /truncated\.mp4/],
    ['a photo as the video', { '--video': i.photo }, /photo\.png/],
    ['points from another image', { '--photo-points': i.otherPoints }, /640×480/],
    ['points that are not JSON', { '--photo-points': i.textJpg }, /notes\.jpg/],
  ];
  for (const [what, over, re] of cases) {
    const r = render([...base(i, over), '--check', '--timeout', '120']);
    assertOneClearError(r, re);
    assert.equal(r.code, 2, `${what}: ${r.stderr}`);
    assert.match(r.stdout, /\[render\] page /, `${what}: the page was used`);
  }
  // --check: the page reads the inputs and nothing more.
  const ok = render([...base(i), '--check']);
  assert.equal(ok.code, 0, ok.stderr);
  assert.match(ok.stdout, /inputs look fine: photo 512×512, video 480×480 · 50 frames · 25 fps/);
  assert.ok(!existsSync(tmp('out.webm')), 'no output written');
  // A JPEG turned by its EXIF orientation: the page measures it as it shows it.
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
  const t = render([...base(i, { '--photo': turned, '--photo-points': null }), '--check']);
  assert.equal(t.code, 0, t.stderr);
  assert.match(t.stdout, /inputs look fine: photo 200×320,/);
});

test('a crossed points file is refused by the page, naming the crossed pair, exit 2', { skip: browserSkip }, () => {
  const i = make();
  const doc = JSON.parse(readFileSync(i.photoPoints, 'utf8'));
  const p = { ...doc.points };
  [p['8.4'], p['8.3'], p['8.1'], p['8.2']] = [p['8.3'], p['8.4'], p['8.2'], p['8.1']];
  const crossed = tmp('crossed.face.json');
  writeFileSync(crossed, JSON.stringify({ ...doc, points: p }));
  const r = render(base(i, { '--photo-points': crossed, '--out': tmp('crossed.webm') }));
  assertOneClearError(r, /crossed\.face\.json: The points in this file are crossed: 8\.4 \(left mouth corner\) is right of 8\.3 \(right mouth corner\)/);
  assert.equal(r.code, 2);
  assert.doesNotMatch(r.stdout, /\[render\] (tracking +\d|tracked in)/, 'refused before tracking');
  assert.ok(!existsSync(tmp('crossed.webm')), 'no output written');
});

/** The page's own message after it read `photo` and `video` through its file inputs. */
async function pageMessages(photo, video) {
  const server = await startPreview();
  const browser = await launch();
  try {
    const page = await browser.newPage();
    await page.route(/\/example\//, (route) => route.abort());
    await page.goto(server.url);
    await page.waitForFunction(() => /Drop a photo/.test(document.querySelector('#message').textContent), null, { timeout: 60000 });
    const said = async (input, file, name) => {
      await page.setInputFiles(input, file);
      await page.waitForFunction((n) => document.querySelector('#message').textContent.includes(n)
        && !/Finding the face/.test(document.querySelector('#message').textContent), name, { timeout: 60000 });
      return page.evaluate(() => ({ level: document.querySelector('#message').dataset.level, text: document.querySelector('#message').textContent.trim() }));
    };
    return { photo: await said('#photo-input', photo, basename(photo)), video: await said('#video-input', video, basename(video)) };
  } finally {
    await browser.close();
    await server.stop();
  }
}

test('a 6000² photo is scaled down and a truncated WebM read as far as it goes: warnings from the page, exit 0', { skip: browserSkip }, async () => {
  const i = make();
  const whole = readFileSync(join(EXAMPLE, 'model.webm'));
  const cut = tmp('cut.webm');
  writeFileSync(cut, whole.subarray(0, Math.floor(whole.length * 0.6)));
  const photoWarning = /Photo “huge\.png” loaded: it is 6000×6000, so it was scaled down to 2048×2048/;
  const videoWarning = /“cut\.webm” looks truncated: its header announces [\d.]+ s but only [\d.]+ s \(\d+ frames\) can be read/;

  const check = render([...base(i, { '--photo': i.huge, '--photo-points': null }), '--check']);
  assert.equal(check.code, 0, `--check failed:\n${check.stdout}\n${check.stderr}`);
  assert.match(check.stdout, new RegExp(`\\[render\\] warning: ${photoWarning.source}`));
  assert.match(check.stdout, /inputs look fine: photo 2048×2048/);

  const out = tmp('cut-talking.webm');
  const r = render(base(i, { '--video': cut, '--out': out }));
  assert.equal(r.code, 0, `render failed:\n${r.stdout}\n${r.stderr}`);
  const warned = r.stdout.split('\n').find((l) => videoWarning.test(l));
  assert.ok(warned, `no truncation warning in:\n${r.stdout}`);
  const readable = Number(/\((\d+) frames\) can be read/.exec(warned)[1]);
  assert.ok(readable > 0 && readable < probe(join(EXAMPLE, 'model.webm')).frames, `${readable} readable frames`);
  assert.ok(Math.abs(probe(out).frames - readable) <= 1, `exported ${probe(out).frames} frames, ${readable} readable`);

  // The page, driven directly, says the same.
  const page = await pageMessages(i.huge, cut);
  const photoSays = /Photo “huge\.png” loaded: [^)]*\)\./.exec(page.photo.text)?.[0];
  assert.equal(page.photo.level, 'warning');
  assert.match(photoSays ?? '', photoWarning, page.photo.text);
  assert.ok(check.stdout.includes(`[render] warning: ${photoSays}`), `the CLI did not print the page's "${photoSays}"`);
  const videoSays = /“cut\.webm” looks truncated: .*? talkface uses what is there\./.exec(page.video.text)?.[0];
  assert.equal(page.video.level, 'warning');
  assert.match(videoSays ?? '', videoWarning, page.video.text);
  assert.ok(warned.includes(`[render] warning: ${videoSays}`), `the CLI did not print the page's "${videoSays}"`);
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
