#!/usr/bin/env node
// `npm run eval` (scripts/eval.sh, which builds what is stale first): the fidelity report. For every video model × photo × tracking mode it renders the talking WebM with
// the batch mode (scripts/render.mjs, `npm run render`), then measures
//   (a) tracking error: the tracks' named points against the reference landmarks, per point
//       mean, p95, worst (value, frame), and overall over the 9 named points (once per clip × mode:
//       tracking does not depend on the photo);
//   (b) mouth-transfer fidelity: the mouth-opening curve of the rendered WebM against the video
//       model's own, both measured by the page's detector (web/src/detect, MediaPipe Face Mesh) on
//       every frame: Pearson correlation and mean absolute difference;
//   (c) PSNR of every output frame against the photo outside the photo's mouth-and-chin box.
// Prints a table, writes eval/results/latest.json and latest.html (or --out DIR).
//
//   node scripts/eval.mjs [--video PATH [--video-ref REF.json]]… [--photo PATH [--photo-ref REF.json]]…
//        [--no-fixtures] [--modes fixed,robust,stabilized] [--frames N] [--step K] [--out DIR] [--chrome PATH] [--keep]
//
// Progress goes to stderr as `[eval] …`; the table to stdout. Bad input: one line `eval: error: …`,
// exit 2. A render or measurement that fails is recorded in the results and the run exits 1.

import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { basename, dirname, extname, join, relative, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { findChrome } from './lib/browser.mjs';
import { enginePointModel } from './engine-node.mjs';
import { InputError, checkFile } from './render-inputs.mjs';
import { MODES, PageError, oneLine, parseArgs as parseRenderArgs, render } from './render.mjs';
import { buildHarness, cropInto, probeVideo, rgbaFrames, rgbaImage, startHarness } from '../eval/harness.mjs';
import {
  REF_POINTS, headFree, headScale, headSummary, meanAbsDiff, mouthBox, openingCurve, pearson, psnrOutside, round, summary, trackingError,
} from '../eval/metrics.mjs';
import { htmlReport, textReport } from '../eval/report.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
/** The fixtures; $TALKFACE_FIXTURES overrides the folder (to try a clone without them). */
const FIXTURES = resolve(ROOT, process.env.TALKFACE_FIXTURES || '../shared/fixtures');
const FIXTURE_CLIPS = ['d18', 'd10', 'd3'];
/** Default modes: the thesis's fixed windows, our tracker, guided by the face detector, with head-motion compensation. */
export const DEFAULT_MODES = ['fixed', 'robust', 'guided', 'stabilized'];
/** The 26 names in the engine's order (the detector's 52 numbers follow it). */
const NAMES = (await enginePointModel())?.names ?? null;
/** Default --step: the detector on every 2nd output frame (15 a second at 30 fps). */
export const DEFAULT_STEP = 2;
/** Longest side of an image given to the detector; larger ones are scaled down (as the page does, 640). */
const DETECT_SIDE = 640;

export const USAGE = `usage: npm run eval -- [--video PATH [--video-ref REF.json]]... [--photo PATH [--photo-ref REF.json]]...
         [--no-fixtures] [--modes LIST] [--frames N] [--step K] [--out DIR] [--chrome PATH] [--keep]

  Without arguments: every clip of ../shared/fixtures/video-models (d18, d10, d3) onto every photo
  of ../shared/fixtures/photos, in the modes ${DEFAULT_MODES.join(', ')}, against the reference
  landmarks of ../shared/fixtures/reference. Skipped (exit 0) when the fixtures are absent.

  --video PATH       also measure this video model (MP4 H.264 or WebM VP8/VP9)
  --video-ref PATH   reference landmarks of the --video before it: a fixture reference
                     (reference/<clip>.json format) or a talkface tracks JSON; without one its
                     tracking error is not measured and its reference frame is placed automatically
  --photo PATH       also use this photo (JPEG, PNG or WebP)
  --photo-ref PATH   reference points of the --photo before it (a fixture reference or a
                     .face.json); without one its points are placed automatically
  --no-fixtures      only the clips and photos given
  --modes LIST       tracking modes, comma-separated, from ${MODES.join(', ')} (default ${DEFAULT_MODES.join(',')});
                     a mode this build of the page lacks is reported as "not available"
  --start FROM       where the video model's reference-frame points come from: "placed" (default:
                     the page's automatic placement, as a user starts) or "reference" (the
                     reference landmarks' frame 0, filled from the template; see eval/README.md)
  --frames N         only the first N frames of each video model (re-encoded to H.264 first)
  --step K           run the detector on every K-th frame of each rendered WebM (default ${DEFAULT_STEP}:
                     one Face Mesh run costs 0.1–0.4 s here); the video model's own frames and
                     the PSNR are always measured on every frame
  --out DIR          where latest.json and latest.html go (default eval/results)
  --chrome PATH      the Chromium or Chrome to use
  --keep             keep the rendered WebMs and tracks (in .cache/eval/run-*)`;

// ---------------------------------------------------------------------------------------------
// Arguments and inputs

export function parseArgs(argv) {
  const o = { videos: [], photos: [], fixtures: true, modes: DEFAULT_MODES, start: 'placed', frames: 0, step: DEFAULT_STEP, out: join(ROOT, 'eval/results'), chrome: null };
  const value = (i, a) => {
    const v = argv[i + 1];
    if (v === undefined || v.startsWith('--')) throw new InputError(`${a} needs a value`);
    return v;
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--help' || a === '-h') o.help = true;
    else if (a === '--no-fixtures') o.fixtures = false;
    else if (a === '--video') o.videos.push({ path: value(i++, a), ref: null });
    else if (a === '--photo') o.photos.push({ path: value(i++, a), ref: null });
    else if (a === '--video-ref' || a === '--photo-ref') {
      const list = a === '--video-ref' ? o.videos : o.photos;
      const v = value(i++, a);
      const last = list[list.length - 1];
      if (!last) throw new InputError(`${a} must follow the ${a.replace('-ref', '')} it belongs to`);
      if (last.ref) throw new InputError(`${a} is given twice for ${last.path}`);
      last.ref = v;
    } else if (a === '--modes') {
      const list = value(i++, a).split(',').map((s) => s.trim()).filter(Boolean);
      const bad = list.filter((m) => !MODES.includes(m));
      if (!list.length || bad.length) throw new InputError(`--modes takes modes from ${MODES.join(', ')}, not ${JSON.stringify(bad.join(',') || '')}`);
      o.modes = [...new Set(list)];
    } else if (a === '--start') {
      const v = value(i++, a);
      if (v !== 'placed' && v !== 'reference') throw new InputError(`--start takes "placed" or "reference", not ${JSON.stringify(v)}`);
      o.start = v;
    } else if (a === '--frames') {
      const n = Number(value(i++, a));
      if (!Number.isInteger(n) || n < 2) throw new InputError('--frames needs a whole number of frames, at least 2');
      o.frames = n;
    } else if (a === '--step') {
      const n = Number(value(i++, a));
      if (!Number.isInteger(n) || n < 1) throw new InputError('--step needs a whole number, at least 1');
      o.step = n;
    } else if (a === '--out') o.out = resolve(value(i++, a));
    else if (a === '--chrome') o.chrome = value(i++, a);
    else if (a === '--keep') o.keep = true;
    else if (a === '--parse-only') o.parseOnly = true; // scripts/eval.sh: refuse bad arguments before building
    else throw new InputError(`unknown argument ${JSON.stringify(a)} (see --help)`);
  }
  return o;
}

function readJson(path, what) {
  if (!existsSync(path)) throw new InputError(`${what} ${path} does not exist`);
  try {
    return JSON.parse(readFileSync(path, 'utf8'));
  } catch (e) {
    throw new InputError(`${what} ${path} is not valid JSON (${oneLine(e)})`);
  }
}

/**
 * A clip's reference landmarks, normalized to `{ names, frames, face }` (named points only):
 * a fixture reference (`points` = names, `frames`, `face`) or a talkface tracks JSON.
 */
export function loadClipRef(path, video) {
  const doc = readJson(path, 'reference');
  if (!doc || !Array.isArray(doc.points) || !Array.isArray(doc.frames) || !doc.frames.length) {
    throw new InputError(`reference ${path} has no "points" list and "frames" (a fixture reference or a tracks JSON)`);
  }
  if (video && doc.width !== undefined && (doc.width !== video.width || doc.height !== video.height)) {
    throw new InputError(`reference ${path} is for a ${doc.width}×${doc.height} video, but the video is ${video.width}×${video.height}`);
  }
  const names = REF_POINTS.filter((n) => doc.points.includes(n));
  if (!['8.4', '8.3', '8.1', '8.2'].every((n) => names.includes(n))) {
    throw new InputError(`reference ${path} lacks some of the points 8.4, 8.3, 8.1, 8.2`);
  }
  const idx = names.map((n) => doc.points.indexOf(n));
  const face = doc.frames.map((f, k) => (Array.isArray(doc.face) ? !!doc.face[k] : true) && Array.isArray(f) && f.length === doc.points.length);
  const frames = doc.frames.map((f, k) => (face[k] ? idx.map((i) => f[i].map(Number)) : null));
  return { path, names, frames, face, width: doc.width, height: doc.height };
}

/** A photo's reference points, `{ name: [x, y] }` for the named points it has. */
export function loadPhotoRef(path, photo) {
  const doc = readJson(path, 'photo reference');
  if (!doc || typeof doc.points !== 'object' || Array.isArray(doc.points)) throw new InputError(`photo reference ${path} has no "points" object`);
  if (photo && (doc.width !== photo.width || doc.height !== photo.height)) {
    throw new InputError(`photo reference ${path} is for a ${doc.width}×${doc.height} image, but the photo is ${photo.width}×${photo.height}`);
  }
  const points = {};
  for (const n of REF_POINTS) if (Array.isArray(doc.points[n])) points[n] = doc.points[n].map(Number);
  if (!['8.4', '8.3', '8.1', '8.2'].every((n) => points[n])) throw new InputError(`photo reference ${path} lacks some of the points 8.4, 8.3, 8.1, 8.2`);
  return points;
}

const stem = (p) => basename(p, extname(p));

/** The clips and photos to measure, checked. */
function gatherInputs(o) {
  const clips = [];
  const photos = [];
  const haveFixtures = o.fixtures && existsSync(join(FIXTURES, 'video-models')) && existsSync(join(FIXTURES, 'photos'));
  if (haveFixtures) {
    for (const c of FIXTURE_CLIPS) {
      const path = join(FIXTURES, 'video-models', `${c}.mp4`);
      const ref = join(FIXTURES, 'reference', `${c}.json`);
      if (existsSync(path)) clips.push({ path, ref: existsSync(ref) ? ref : null, name: c });
    }
    for (const f of readdirSync(join(FIXTURES, 'photos')).sort()) {
      if (!/\.(jpe?g|png|webp)$/i.test(f)) continue;
      const ref = join(FIXTURES, 'reference', `${stem(f)}.json`);
      photos.push({ path: join(FIXTURES, 'photos', f), ref: existsSync(ref) ? ref : null, name: stem(f) });
    }
  }
  for (const v of o.videos) clips.push({ ...v, name: stem(v.path) });
  for (const p of o.photos) photos.push({ ...p, name: stem(p.path) });
  const unique = (list) => {
    const seen = new Map();
    for (const x of list) {
      const k = seen.get(x.name) ?? 0;
      seen.set(x.name, k + 1);
      if (k) x.name = `${x.name}-${k + 1}`;
    }
  };
  unique(clips);
  unique(photos);
  for (const c of clips) {
    c.info = mediaSize(c.path, 'video');
    c.reference = c.ref ? loadClipRef(c.ref, c.info) : null;
  }
  for (const p of photos) {
    p.info = mediaSize(p.path, 'photo');
    p.reference = p.ref ? loadPhotoRef(p.ref, p.info) : null;
  }
  return { clips, photos, haveFixtures };
}

/** `{ width, height }` of a photo or a video as ffprobe reads it (the page judges the file when it renders). */
function mediaSize(path, what) {
  checkFile(path, what);
  const r = spawnSync('ffprobe', ['-v', 'error', '-select_streams', 'v:0', '-show_entries', 'stream=codec_name,width,height', '-of', 'json', path], { encoding: 'utf8' });
  const s = r.status === 0 ? JSON.parse(r.stdout).streams?.[0] : null;
  if (what === 'photo' && !['mjpeg', 'png', 'webp'].includes(s?.codec_name)) throw new InputError(`photo ${path} is not a JPEG, PNG or WebP image`);
  if (!s || !(s.width > 0 && s.height > 0)) throw new InputError(`${what} ${path} is not a video ffprobe can read`);
  return { width: s.width, height: s.height };
}

/** The tracking modes this build of the page offers (its `#mode-select`). */
function pageModes() {
  const html = readFileSync(join(ROOT, 'dist/index.html'), 'utf8');
  const sel = /<select[^>]*id="mode-select"[^>]*>([\s\S]*?)<\/select>/.exec(html);
  return sel ? [...sel[1].matchAll(/<option[^>]*value="([^"]+)"/g)].map((m) => m[1]) : [];
}

// ---------------------------------------------------------------------------------------------
// Measuring

const say = (s) => process.stderr.write(`[eval] ${s}\n`);

/** Named points `{ name: [x, y] }` of one detector result (offset by a crop's origin), or null. */
function named(r, dx = 0, dy = 0) {
  if (!r || !r.found) return null;
  if (!NAMES) throw new Error('the engine is not built (bash scripts/build-wasm.sh)');
  const out = {};
  for (const n of REF_POINTS) {
    const i = NAMES.indexOf(n);
    out[n] = [r.points[2 * i] + dx, r.points[2 * i + 1] + dy];
  }
  return out;
}

function faceFile(path, width, height, points) {
  writeFileSync(path, `${JSON.stringify({ format: 'talkface.face/1', width, height, points }, null, 1)}\n`);
  return path;
}

/** The first `n` frames of a clip, re-encoded to H.264 (nearly lossless) with its audio. */
function trimClip(src, n, fps, dest) {
  execFileSync('ffmpeg', ['-v', 'error', '-nostdin', '-y', '-i', src, '-map', '0:v:0', '-map', '0:a:0?', '-frames:v', String(n),
    '-t', String(n / (fps || 30)), '-c:v', 'libx264', '-preset', 'veryfast', '-crf', '8', '-pix_fmt', 'yuv420p',
    '-c:a', 'aac', '-b:a', '128k', dest]);
  return dest;
}

/** One clip's files: the trimmed copy (--frames), the reference frame's points file. */
function prepareClip(c, o, work) {
  const probe = probeVideo(c.path);
  c.width = probe.width;
  c.height = probe.height;
  c.fps = probe.fps;
  c.media = c.path;
  if (o.frames && probe.frames > o.frames) {
    c.media = trimClip(c.path, o.frames, probe.fps, join(work, `${c.name}.trim.mp4`));
    if (c.reference) {
      c.reference.frames = c.reference.frames.slice(0, o.frames);
      c.reference.face = c.reference.face.slice(0, o.frames);
    }
  }
  c.frames = o.frames ? Math.min(o.frames, probe.frames) : probe.frames;
  c.points = null;
  if (o.start === 'reference' && c.reference && c.reference.face[0]) {
    const pts = Object.fromEntries(c.reference.names.map((n, k) => [n, c.reference.frames[0][k]]));
    c.points = faceFile(join(work, `${c.name}.face.json`), c.width, c.height, pts);
  }
}

/** The video model's own opening curve, measured by the detector on its frames. */
async function measureModel(c, harness) {
  const t0 = Date.now();
  const res = await harness.detectSequence(rgbaFrames(c.media, c.width, c.height, c.frames), c.width, c.height, { maxSide: DETECT_SIDE });
  const pts = res.map((r) => named(r));
  const curve = openingCurve(pts, 0);
  c.model = {
    source: 'detector (web/src/detect, Face Mesh tracked over the frames) on the video model\'s frames',
    frames: res.length,
    missed: pts.filter((p) => !p).length,
    mw0: curve.mw0,
    ratio: curve.ratio,
    outer: curve.outer,
    gapPx: curve.gapPx,
    anchors: res.map((r) => (r.found ? r.anchors : null)),
  };
  c.model.ratioHead = headFree(curve.ratio, headScale(c.model.anchors, 0));
  // The same curve from the reference landmarks, to show how close the two detectors are.
  if (c.reference && c.reference.names.includes('2.2') && c.reference.names.includes('2.3')) {
    const rp = c.reference.frames.map((f) => (f ? Object.fromEntries(c.reference.names.map((n, k) => [n, f[k]])) : null));
    const rc = openingCurve(rp, 0);
    c.refCurve = { mw0: rc.mw0, ratio: rc.ratio };
    c.model.vsReference = { pearson: pearson(curve.ratio, rc.ratio), madRatio: meanAbsDiff(curve.ratio, rc.ratio) };
  }
  say(`${c.name}: ${res.length} frames of the video model measured in ${((Date.now() - t0) / 1000).toFixed(0)} s`
    + `${c.model.missed ? `, no face in ${c.model.missed}` : ''}${c.model.vsReference ? `, r = ${c.model.vsReference.pearson.toFixed(3)} against the reference's curve` : ''}`);
}

/** One photo: its points (reference, else the detector's), its mouth box, the detector's crop. */
async function preparePhoto(p, harness, work) {
  const { width: W, height: H } = p.info;
  p.width = W;
  p.height = H;
  const rgba = rgbaImage(p.path, W, H);
  const [det] = await harness.detectSequence([rgba], W, H, { maxSide: DETECT_SIDE });
  p.detected = named(det);
  p.named = p.reference ?? p.detected;
  if (!p.named) throw new InputError(`no face found in the photo ${p.path}: give --photo-ref`);
  p.points = p.reference ? faceFile(join(work, `${p.name}.face.json`), W, H, p.reference) : null;
  p.box = mouthBox(p.named, W, H);
  // The output's face does not move: the detector sees a fixed square around it (twice the face
  // mesh's size, as the detector's own second pass), or the whole frame when that is small.
  if (Math.max(W, H) <= DETECT_SIDE || !det?.found) {
    p.crop = { x: 0, y: 0, w: W, h: H };
  } else {
    const [x0, y0, x1, y1] = det.box;
    const side = Math.min(W, H, Math.round(2 * Math.max(x1 - x0, y1 - y0)));
    const x = Math.max(0, Math.min(W - side, Math.round((x0 + x1) / 2 - side / 2)));
    const y = Math.max(0, Math.min(H - side, Math.round((y0 + y1) / 2 - side / 2)));
    p.crop = { x, y, w: side, h: side };
  }
}

/** The mean of a frame's points ([[x, y], …]). */
function meanPoint(pts) {
  const n = pts.length || 1;
  return [pts.reduce((a, p) => a + p[0], 0) / n, pts.reduce((a, p) => a + p[1], 0) / n];
}

/** Renders one clip × mode × photo; resolves to `{ ok, out, tracks, secs, error }`, never rejects. */
async function renderOne(job, o, work) {
  const { clip, mode, photo, wantTracks } = job;
  const tag = `${clip.name}/${photo.name}/${mode}`;
  const out = join(work, `${clip.name}.${photo.name}.${mode}.webm`);
  const tracks = wantTracks ? join(work, `${clip.name}.${mode}.tracks.json`) : null;
  const args = ['--photo', photo.path, '--video', clip.media, '--out', out, '--mode', mode];
  if (photo.points) args.push('--photo-points', photo.points);
  if (clip.points) args.push('--video-points', clip.points);
  if (tracks) args.push('--tracks', tracks);
  if (o.chrome) args.push('--chrome', o.chrome);
  const t0 = Date.now();
  try {
    await render(parseRenderArgs(args), (line) => {
      if (/^warning|tracked in|exported in/.test(line)) say(`render ${tag}: ${line}`);
    });
    return { ok: true, out, tracks, secs: (Date.now() - t0) / 1000 };
  } catch (e) {
    say(`render ${tag} failed: ${oneLine(e)}`);
    return { ok: false, error: oneLine(e), page: e instanceof PageError, secs: (Date.now() - t0) / 1000 };
  }
}

/** Measures one rendered WebM: its opening curve (detector) and PSNR outside the mouth box. */
async function measureOutput(job, rendered, harness, step) {
  const { clip, photo } = job;
  const probe = probeVideo(rendered.out);
  const W = probe.width;
  const H = probe.height;
  // The page scales photos above 2048 px down: compare at the output's size.
  const sx = W / photo.width;
  const sy = H / photo.height;
  const ref = rgbaImage(photo.path, W, H);
  const box = { x0: Math.floor(photo.box.x0 * sx), x1: Math.ceil(photo.box.x1 * sx), y0: Math.floor(photo.box.y0 * sy), y1: Math.ceil(photo.box.y1 * sy) };
  const crop = {
    x: Math.round(photo.crop.x * sx), y: Math.round(photo.crop.y * sy),
    w: Math.min(W, Math.round(photo.crop.w * sx)), h: Math.min(H, Math.round(photo.crop.h * sy)),
  };
  crop.x = Math.min(crop.x, W - crop.w);
  crop.y = Math.min(crop.y, H - crop.h);
  const whole = crop.w === W && crop.h === H;
  const cropBuf = whole ? null : Buffer.alloc(crop.w * crop.h * 4);
  const psnr = [];
  const measured = [];
  async function* frames() {
    let k = 0;
    for await (const f of rgbaFrames(rendered.out, W, H, clip.frames)) {
      psnr.push(psnrOutside(f, ref, W, H, box));
      if (k % step === 0) {
        measured.push(k);
        yield whole ? f : cropInto(f, W, crop.x, crop.y, crop.w, crop.h, cropBuf);
      }
      k++;
    }
  }
  const res = await harness.detectSequence(frames(), crop.w, crop.h, { maxSide: DETECT_SIDE });
  // The curve over all frames, NaN where the detector did not run (--step) or found no face.
  const pts = new Array(psnr.length).fill(null);
  const anchors = new Array(psnr.length).fill(null);
  res.forEach((r, i) => {
    pts[measured[i]] = named(r, crop.x, crop.y);
    anchors[measured[i]] = r.found ? r.anchors : null;
  });
  const curve = openingCurve(pts, 0);
  const n = Math.min(curve.ratio.length, clip.model.ratio.length);
  const model = clip.model.ratio.slice(0, n);
  const outRatio = curve.ratio.slice(0, n);
  const madRatio = meanAbsDiff(model, outRatio);
  // The same with each side's head scale taken out (the photo's head is still; the model's is not).
  const modelHead = clip.model.ratioHead.slice(0, n);
  const outHead = headFree(outRatio, headScale(anchors.slice(0, n), 0));
  // The engine moves the photo's mouth as the model's moved since the reference frame (scaling.rs):
  // the same difference on the two curves' changes since frame 0 leaves out their rest openings.
  const madDelta = meanAbsDiff(model.map((v) => v - model[0]), outRatio.map((v) => v - outRatio[0]));
  const ps = summary(psnr.map((v) => -v));
  return {
    frames: psnr.length,
    measuredFrames: res.length,
    modelFrames: clip.model.ratio.length,
    missed: res.filter((r) => !r.found).length,
    pearson: pearson(model, outRatio),
    pearsonOuter: pearson(clip.model.outer.slice(0, n), curve.outer.slice(0, n)),
    pearsonHead: pearson(modelHead, outHead),
    madHead: meanAbsDiff(modelHead, outHead),
    madRatio,
    madPx: madRatio * curve.mw0,
    madDelta,
    madDeltaPx: madDelta * curve.mw0,
    mw0: curve.mw0,
    outputSize: [W, H],
    box,
    psnr: { mean: summary(psnr).mean, min: -ps.worst, minFrame: ps.worstFrame },
    curve: outRatio,
    gapPx: curve.gapPx.slice(0, n),
  };
}

// ---------------------------------------------------------------------------------------------
// The run

const r2 = (v) => round(v, 2);
const r4 = (v) => round(v, 4);

export async function runEval(o) {
  const started = Date.now();
  const { clips, photos, haveFixtures } = gatherInputs(o);
  if (!clips.length) {
    if (!o.videos.length && !o.photos.length) {
      return { skipped: `${o.fixtures ? `${relative(process.cwd(), FIXTURES) || FIXTURES} is absent and no` : 'no'} --video given: nothing to measure` };
    }
    throw new InputError('no video model to measure: give --video PATH');
  }
  if (!photos.length) throw new InputError('no photo to use: give --photo PATH');
  const chrome = findChrome(o.chrome);
  const offered = pageModes();
  const modes = o.modes.map((m) => ({ mode: m, available: offered.includes(m) }));
  for (const m of modes) if (!m.available) say(`mode ${m.mode}: not available in this build of the page (it offers ${offered.join(', ')})`);

  // Each run has its own folder for the renders (removed at the end unless --keep) and its own
  // build of the harness page, so that runs side by side do not meet.
  mkdirSync(join(ROOT, '.cache/eval'), { recursive: true });
  const work = mkdtempSync(join(ROOT, '.cache/eval/run-'));
  const dist = join(work, 'harness');
  let harness;
  try {
    buildHarness(ROOT, dist);
    harness = await startHarness(dist, chrome);
  } catch (e) {
    rmSync(work, { recursive: true, force: true });
    throw e;
  }
  let failures = 0;
  const tracking = [];
  const transfer = [];
  try {
    for (const p of photos) await preparePhoto(p, harness, work);
    const jobs = [];
    for (const clip of clips) {
      for (const m of modes.filter((x) => x.available)) {
        photos.forEach((photo, k) => jobs.push({ clip, mode: m.mode, photo, wantTracks: k === 0 }));
      }
    }
    for (const c of clips) prepareClip(c, o, work);
    // Renders run one ahead of the measuring (each in its own browser and server): while one
    // WebM is measured (and a clip's own curve, before its first WebM), the next one renders.
    let next = jobs.length ? renderOne(jobs[0], o, work) : null;
    for (let i = 0; i < jobs.length; i++) {
      const job = jobs[i];
      const rendered = await next;
      next = i + 1 < jobs.length ? renderOne(jobs[i + 1], o, work) : null;
      const row = { clip: job.clip.name, photo: job.photo.name, mode: job.mode, renderSeconds: r2(rendered.secs) };
      if (!rendered.ok) {
        failures++;
        transfer.push({ ...row, status: 'error', error: rendered.error });
        if (job.wantTracks) tracking.push({ clip: job.clip.name, mode: job.mode, status: 'error', error: rendered.error });
        continue;
      }
      if (job.wantTracks) {
        const t = JSON.parse(readFileSync(rendered.tracks, 'utf8'));
        if (!job.clip.reference) {
          tracking.push({ clip: job.clip.name, mode: job.mode, status: 'no reference' });
        } else {
          const e = trackingError(t, job.clip.reference);
          tracking.push({
            clip: job.clip.name, mode: job.mode, status: 'ok', frames: e.frames, framesCompared: e.framesCompared,
            mean: r2(e.overall.mean), p95: r2(e.overall.p95), worst: r2(e.overall.worst),
            worstFrame: e.worstFrame.frame, worstFrameMean: r2(e.worstFrame.meanPx),
            points: Object.fromEntries(Object.entries(e.points).map(([n, s]) => [n, { mean: r2(s.mean), p95: r2(s.p95), worst: r2(s.worst), worstFrame: s.worstFrame }])),
            perFrameMean: e.perFrameMean,
            head: headSummary(t.head, meanPoint(t.frames[t.referenceFrame ?? 0])),
          });
        }
      }
      const t0 = Date.now();
      try {
        if (!job.clip.model) await measureModel(job.clip, harness);
        const m = await measureOutput(job, rendered, harness, o.step);
        transfer.push({
          ...row, status: 'ok', frames: m.frames, measuredFrames: m.measuredFrames, missed: m.missed, pearson: r4(m.pearson),
          pearsonOuter: r4(m.pearsonOuter), pearsonHead: r4(m.pearsonHead), madHead: r4(m.madHead), madRatio: r4(m.madRatio), madPx: r2(m.madPx),
          madDelta: r4(m.madDelta), madDeltaPx: r2(m.madDeltaPx),
          mw0: r2(m.mw0), psnrMean: r2(m.psnr.mean), psnrMin: r2(m.psnr.min), psnrMinFrame: m.psnr.minFrame, box: m.box,
          measureSeconds: r2((Date.now() - t0) / 1000), curve: m.curve.map(r4),
        });
        say(`${row.clip}/${row.photo}/${row.mode}: r = ${m.pearson.toFixed(3)}, head-free r = ${m.pearsonHead.toFixed(3)}, MAD ${m.madRatio.toFixed(4)} MW (${m.madPx.toFixed(2)} px), `
          + `PSNR ${m.psnr.mean.toFixed(1)} dB (min ${m.psnr.min.toFixed(1)}); render ${rendered.secs.toFixed(0)} s, measured in ${((Date.now() - t0) / 1000).toFixed(0)} s`);
      } catch (e) {
        failures++;
        say(`measuring ${row.clip}/${row.photo}/${row.mode} failed: ${oneLine(e)}`);
        transfer.push({ ...row, status: 'error', error: oneLine(e) });
      }
    }
  } finally {
    await harness.close();
    if (o.keep) say(`kept the renders in ${relative(process.cwd(), work)}`);
    else rmSync(work, { recursive: true, force: true });
  }
  for (const m of modes.filter((x) => !x.available)) {
    for (const c of clips) {
      tracking.push({ clip: c.name, mode: m.mode, status: 'not available' });
      for (const p of photos) transfer.push({ clip: c.name, photo: p.name, mode: m.mode, status: 'not available' });
    }
  }
  const order = (list) => list.sort((a, b) => clips.findIndex((c) => c.name === a.clip) - clips.findIndex((c) => c.name === b.clip)
    || (a.photo && b.photo ? photos.findIndex((p) => p.name === a.photo) - photos.findIndex((p) => p.name === b.photo) : 0)
    || o.modes.indexOf(a.mode) - o.modes.indexOf(b.mode));
  const rel = (p) => (p ? relative(ROOT, p) : null);
  return {
    failures,
    results: {
      format: 'talkface.eval/1',
      date: new Date().toISOString(),
      seconds: Math.round((Date.now() - started) / 1000),
      machine: { cpus: os.cpus().length, cpu: os.cpus()[0]?.model ?? '', node: process.version },
      fixtures: haveFixtures,
      frameLimit: o.frames || null,
      step: o.step,
      start: o.start,
      definitions: {
        trackingError: 'Euclidean distance (px, video model pixels) between the tracked point and the reference landmark, per frame with a face in the reference; "overall" pools the 9 named points over all frames.',
        opening: 'inner-lip gap 2.3.y − 2.2.y (Face Mesh landmarks 14 and 13) divided by the mouth width 8.3.x − 8.4.x at the reference frame (frame 0) of the same sequence; measured by web/src/detect on every frame of the video model and on every `step`-th frame of the rendered WebM (Face Mesh tracking the face from one measured frame to the next); the curves are compared on the frames measured on both sides.',
        pearson: 'Pearson correlation of the two opening curves, frame by frame.',
        pearsonHead: 'the same with each curve divided by its own head scale (outer eye-corner distance, Face Mesh 33–263, over frame 0\'s): a step towards the camera or away from it no longer counts as opening; the measure for head-motion compensation.',
        madHead: 'mean absolute difference of the two head-free curves, in mouth widths.',
        pearsonOuter: 'the same for the outer-lip height 8.2.y − 8.1.y (Face Mesh 17 and 0) over the same mouth width: a second view, less sensitive to how the detector reads the inner contour of a re-shaped mouth.',
        madRatio: 'mean absolute difference of the two opening curves, in mouth widths.',
        madPx: 'madRatio times the output\'s mouth width at frame 0, in output (photo) pixels.',
        madDelta: 'the same on the changes of the two curves since the reference frame (each minus its frame-0 value): the engine moves the photo\'s mouth as the model\'s moved since that frame, so this leaves out the difference between the two mouths\' rest openings (madDeltaPx in output pixels).',
        psnr: 'PSNR (dB, R G B) of each output frame against the photo, leaving out the box around the photo\'s named points grown by 0.6 mouth widths left, right and down and 0.5 up.',
        modelCurve: 'the video model\'s curve is measured by the same detector as the output\'s; the reference landmarks\' curve is shown beside it (vsReference).',
      },
      modes: { requested: o.modes, offered, notAvailable: modes.filter((m) => !m.available).map((m) => m.mode) },
      clips: clips.map((c) => ({
        name: c.name, path: rel(c.path), width: c.width, height: c.height, fps: round(c.fps, 3), frames: c.frames,
        reference: rel(c.ref), model: c.model && {
          source: c.model.source, frames: c.model.frames, missed: c.model.missed, mw0: r2(c.model.mw0),
          vsReference: c.model.vsReference && { pearson: r4(c.model.vsReference.pearson), madRatio: r4(c.model.vsReference.madRatio) },
          curve: c.model.ratio.map(r4),
          curveHead: c.model.ratioHead.map(r4),
        },
        referenceCurve: c.refCurve ? c.refCurve.ratio.map(r4) : null,
      })),
      photos: photos.map((p) => ({
        name: p.name, path: rel(p.path), width: p.width, height: p.height, reference: rel(p.ref),
        points: p.named && Object.fromEntries(Object.entries(p.named).map(([n, v]) => [n, v.map(r2)])), box: p.box, detectorCrop: p.crop,
      })),
      tracking: order(tracking),
      transfer: order(transfer),
    },
  };
}

async function main() {
  let o;
  try {
    o = parseArgs(process.argv.slice(2));
  } catch (e) {
    process.stderr.write(`eval: error: ${oneLine(e)}\n`);
    return 2;
  }
  if (o.help) {
    console.log(USAGE);
    return 0;
  }
  if (o.parseOnly) return 0;
  try {
    const r = await runEval(o);
    if (r.skipped) {
      console.log(`eval: skipped: ${r.skipped}`);
      return 0;
    }
    mkdirSync(o.out, { recursive: true });
    writeFileSync(join(o.out, 'latest.json'), `${JSON.stringify(r.results, null, 1)}\n`);
    writeFileSync(join(o.out, 'latest.html'), htmlReport(r.results));
    process.stdout.write(textReport(r.results));
    say(`wrote ${relative(process.cwd(), join(o.out, 'latest.json'))} and latest.html in ${r.results.seconds} s`);
    return r.failures ? 1 : 0;
  } catch (e) {
    process.stderr.write(`eval: error: ${oneLine(e)}\n`);
    return e instanceof InputError ? 2 : 1;
  }
}

if (process.argv[1] && import.meta.url === pathToFileURL(resolve(process.argv[1])).href) {
  main().then((code) => process.exit(code));
}
