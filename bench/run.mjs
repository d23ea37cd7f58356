#!/usr/bin/env node
// `npm run bench` (through scripts/bench.sh, which builds what is stale first): talkface beside
// OpenCV.js and a bare WebCodecs transcode, in one run of headless Chromium, plus the native
// criterion benches. Prints ONE table and writes it as JSON and markdown.
//
//   node bench/run.mjs [--smoke] [--rounds N] [--frames N] [--export-rounds N] [--memory-rounds N] [--no-micro] [--no-export] [--no-track]
//        [--alt-dist DIR]  (also time the export of another build of the page, e.g. another branch's dist/)
//        [--long-seconds S] [--short-seconds S] [--no-native] [--no-memory] [--out DIR]
//
// Memory: each model is tracked once and exported --memory-rounds times (3); its row is the export
// with the median peak.
// --smoke: a tiny synthetic clip, 1 round, tiny memory models, no native benches; results go to
// .cache/bench/smoke.{json,md} (the full run writes bench/results/latest.{json,md}).
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { gzipSync } from 'node:zlib';
import { launch, launchPersistent, startPreview } from '../scripts/lib/browser.mjs';
import { mainCase, syntheticModel } from './media.mjs';
import { MemorySampler } from './memory.mjs';
import { trackBench } from '../scripts/bench-track.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const CACHE = join(ROOT, '.cache', 'bench');

// ------------------------------------------------------------------------------------------
// Arguments

function parseArgs(argv) {
  const o = { smoke: false, native: true, memory: true, exportRun: true, microRun: true, trackRun: true };
  const num = (a, v) => {
    const n = Number(v);
    if (!(n > 0)) throw new Error(`${a} needs a positive number`);
    return n;
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--smoke') o.smoke = true;
    else if (a === '--no-native') o.native = false;
    else if (a === '--no-memory') o.memory = false;
    else if (a === '--no-export') o.exportRun = false;
    else if (a === '--no-micro') o.microRun = false;
    else if (a === '--no-track') o.trackRun = false;
    else if (a === '--alt-dist') o.altDist = resolve(argv[++i]);
    else if (a === '--rounds') o.rounds = num(a, argv[++i]);
    else if (a === '--frames') o.frames = num(a, argv[++i]);
    else if (a === '--export-rounds') o.exportRounds = num(a, argv[++i]);
    else if (a === '--memory-rounds') o.memoryRounds = num(a, argv[++i]);
    else if (a === '--long-seconds') o.longSeconds = num(a, argv[++i]);
    else if (a === '--short-seconds') o.shortSeconds = num(a, argv[++i]);
    else if (a === '--out') o.out = resolve(argv[++i]);
    else if (a === '--help' || a === '-h') o.help = true;
    else throw new Error(`unknown argument ${a}`);
  }
  const d = o.smoke
    ? { rounds: 1, frames: 8, exportRounds: 1, memoryRounds: 1, shortSeconds: 1, longSeconds: 2, native: false, memW: 320, memH: 240, out: CACHE, base: 'smoke' }
    : { rounds: 7, frames: 60, exportRounds: 3, memoryRounds: 3, shortSeconds: 10, longSeconds: 300, native: o.native, memW: 1280, memH: 720, out: join(ROOT, 'bench', 'results'), base: 'latest' };
  return {
    ...o, rounds: o.rounds ?? d.rounds, frames: o.frames ?? d.frames, exportRounds: o.exportRounds ?? d.exportRounds,
    memoryRounds: Math.round(o.memoryRounds ?? d.memoryRounds),
    shortSeconds: o.shortSeconds ?? d.shortSeconds, longSeconds: o.longSeconds ?? d.longSeconds,
    native: o.smoke ? false : o.native, memW: d.memW, memH: d.memH, out: o.out ?? d.out, base: d.base,
  };
}

const say = (s) => console.error(`[bench] ${s}`);
const median = (xs) => {
  const v = xs.filter(Number.isFinite).sort((a, b) => a - b);
  if (!v.length) return NaN;
  const m = v.length >> 1;
  return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
};

// ------------------------------------------------------------------------------------------
// The bench page: NCC, tracking, compositing (talkface plain / SIMD vs OpenCV.js)

async function openBench(browser, url) {
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e.message || e)));
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  await page.goto(url);
  await page.waitForFunction(() => window.bench, null, { timeout: 60000 }).catch((e) => {
    throw new Error(`the bench page did not start: ${errors.join('; ') || e.message}`);
  });
  return page;
}

async function micro(page, c, o) {
  say(`bench page: decoding ${o.frames} frames of ${c.clip.label}, tracking them, loading OpenCV.js`);
  const info = await page.evaluate((a) => window.bench.setup(a), {
    clip: c.clip.name, photo: c.photo.name, frames: o.frames, refPoints: c.clip.named, photoPoints: c.photo.named,
  });
  say(`setup ${info.setupSeconds.toFixed(1)} s: ${info.frames} frames ${info.width}×${info.height}, photo ${info.photo.width}×${info.photo.height}, SIMD ${info.simd}, isolated ${info.crossOriginIsolated}, OpenCV ${info.opencv.version}`);
  const tests = ['ncc-thesis', 'ncc-robust', 'track', 'compose'];
  const runs = Object.fromEntries(tests.map((t) => [t, {}]));
  // An untimed round first: V8 compiles wasm with its baseline compiler and optimises hot
  // functions later; the rounds should see the optimised code of every engine.
  for (const test of tests) await page.evaluate((a) => window.bench.round(a), { test, order: 0 });
  for (let r = 0; r < o.rounds; r++) {
    for (const test of tests) {
      const res = await page.evaluate((a) => window.bench.round(a), { test, order: r });
      for (const [k, v] of Object.entries(res)) (runs[test][k] ??= []).push(v);
    }
    say(`round ${r + 1}/${o.rounds}: ${tests.map((t) => `${t} ${Object.entries(runs[t]).map(([k, v]) => `${k} ${v[v.length - 1].toFixed(3)}`).join(' ')}`).join(' | ')}`);
  }
  const med = Object.fromEntries(tests.map((t) => [t, Object.fromEntries(Object.entries(runs[t]).map(([k, v]) => [k, median(v)]))]));
  return { info, runs, med };
}

// ------------------------------------------------------------------------------------------
// The talkface page (dist/), driven through its selector contract (web/README.md)

/**
 * Prepended to the page's worker scripts in the memory runs only: keeps every wasm memory the
 * worker instantiates in `self.__benchWasm`, so that its size can be read over CDP at any time.
 * (Runtime.queryObjects finds them too, but walking a worker's heap during an export crashed
 * the renderer.)
 */
const WASM_HOOK = `(() => { const keep = (self.__benchWasm ||= []); for (const name of ['instantiateStreaming', 'instantiate']) {
  const f = WebAssembly[name]; if (!f) continue;
  WebAssembly[name] = async function (...a) { const r = await f.apply(this, a); const inst = r instanceof WebAssembly.Instance ? r : r && r.instance;
    if (inst) for (const v of Object.values(inst.exports)) if (v instanceof WebAssembly.Memory) keep.push(v); return r; };
} })();
`;

/**
 * `engine`: 'plain' or 'simd' serves that build of web/src/wasm-pkg for any engine .wasm the page
 * asks for (both builds share one JS glue), so that the export can be timed with each whatever
 * build the page picks by itself; null leaves the page alone.
 */
async function openTalkface(browser, server, { hookWasm = false, engine = null, context: given = null } = {}) {
  const engineBody = engine && readFileSync(join(ROOT, 'web/src/wasm-pkg', engine === 'simd' ? 'talkface_simd_bg.wasm' : 'talkface_bg.wasm'));
  const context = given ?? await browser.newContext({ acceptDownloads: true, viewport: { width: 1280, height: 900 } });
  const wasm = new Set();
  const errors = [];
  // The page must not reach out, nor load its built-in example (it would track it meanwhile).
  await context.route('**/*', async (route) => {
    const u = route.request().url();
    if (u.startsWith(`${server.origin}/example/`)) return route.abort();
    if (engineBody && u.startsWith(server.origin) && /\/talkface(_simd)?_bg[^/]*\.wasm$/.test(u)) {
      return route.fulfill({ status: 200, contentType: 'application/wasm', body: engineBody });
    }
    if (hookWasm && u.startsWith(server.origin) && /\/assets\/[^/]*worker[^/]*\.js$/.test(u)) {
      const r = await route.fetch();
      return route.fulfill({ response: r, body: WASM_HOOK + (await r.text()) });
    }
    if (u.startsWith(server.origin) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
    return route.abort();
  });
  context.on('request', (r) => {
    const m = /\/(talkface(_simd)?_bg)[^/]*\.wasm/.exec(r.url());
    if (m) wasm.add(m[2] ? 'simd' : 'plain');
  });
  const page = context.pages()[0] ?? await context.newPage();
  page.on('pageerror', (e) => errors.push(String(e.message || e)));
  await page.goto(server.url, { waitUntil: 'load' });
  await page.waitForFunction(() => document.body.dataset.state && !/^\s*loading\b/i.test(document.getElementById('message')?.textContent || ''), null, { timeout: 60000 });
  return { context, page, wasm, errors };
}

async function waitMessage(page, re, timeout = 120000) {
  await page.waitForFunction((src) => {
    const m = document.getElementById('message');
    if (m.dataset.level === 'error') return true;
    return new RegExp(src).test(m.textContent || '');
  }, re.source, { timeout });
  const m = await page.evaluate(() => ({ level: document.getElementById('message').dataset.level, text: document.getElementById('message').textContent }));
  if (m.level === 'error') throw new Error(`the page says: ${m.text}`);
  return m.text;
}

/** The text of #message now. */
const messageText = (page) => page.evaluate(() => document.getElementById('message').textContent || '');

/**
 * Gives the page a file and waits until it has taken it: #message changed (or matches `re`), no
 * job or automatic point placement runs, and nothing changed for a moment.
 */
async function giveFile(page, selector, file, re) {
  const before = await messageText(page);
  await page.setInputFiles(selector, file);
  await page.waitForFunction(([prev, src]) => {
    const m = document.getElementById('message');
    const t = m.textContent || '';
    if (m.dataset.level === 'error') return true;
    const busy = !document.getElementById('progress').hidden || document.querySelector('[data-detect="running"]');
    return !busy && (src ? new RegExp(src).test(t) : t !== prev);
  }, [before, re ? re.source : ''], { timeout: 300000 });
  const m = await page.evaluate(() => ({ level: document.getElementById('message').dataset.level, text: document.getElementById('message').textContent }));
  if (m.level === 'error') throw new Error(`the page refused ${file}: ${m.text}`);
}

async function loadAndTrack(tp, { photo, photoPoints, video, videoPoints }) {
  const { page } = tp;
  if (await page.locator('#own-files-button').isVisible()) await page.click('#own-files-button');
  await giveFile(page, '#photo-input', photo);
  await giveFile(page, '#video-input', video);
  await page.waitForFunction(() => window.talkfaceDebug, null, { timeout: 300000 });
  await giveFile(page, '#photo-points-input', photoPoints, /Loaded photo points/);
  await giveFile(page, '#video-points-input', videoPoints, /Loaded reference-frame points/);
  // Robust tracking: the rows measure the export, and guided tracking (the page's default) would
  // first run Face Mesh on every frame (about 15 min for the 5-minute memory model here).
  await page.selectOption('#mode-select', 'robust');
  const t0 = Date.now();
  await page.click('#track-button');
  await page.waitForFunction(() => document.body.dataset.state === 'tracked', null, { timeout: 1800000 });
  const text = await waitMessage(page, /Tracked \d+ frames/);
  return { seconds: (Date.now() - t0) / 1000, text };
}

/** One export through #export-button; the page's own report: fps and compositing ms a frame. */
async function exportOnce(tp, onStart) {
  const { page } = tp;
  const dl = page.waitForEvent('download', { timeout: 3600000 });
  const t0 = Date.now();
  await page.click('#export-button');
  if (onStart) await onStart();
  const d = await dl;
  const bytes = statSync(await d.path()).size; // fully received
  const text = await waitMessage(page, /Downloaded .* encoded at/);
  await page.waitForFunction(() => document.body.dataset.state === 'tracked', null, { timeout: 60000 });
  const m = /(\d+) frames, (\w+).*encoded at ([\d.]+) frames\/s \(compositing ([\d.]+) ms/.exec(text);
  if (!m) throw new Error(`cannot read the export report: ${text}`);
  if (process.env.BENCH_KEEP_EXPORT) await d.saveAs(join(process.env.BENCH_KEEP_EXPORT, `export-${Date.now()}.webm`));
  await d.delete().catch(() => {});
  // Where a frame's time went, in the worker (ms a frame; web/src/job.worker.ts `stages`).
  const last = await page.evaluate(() => window.talkfaceDebug?.lastExport ?? null);
  return {
    frames: Number(m[1]), codec: m[2].toLowerCase(), fps: Number(m[3]), composeMs: Number(m[4]), wall: (Date.now() - t0) / 1000, bytes,
    stages: last?.stages ?? null, sink: last?.sink ?? 'memory',
  };
}

async function exportBench(browser, servers, c, o, benchPage, simd, size) {
  // The page as it is (it picks its engine build itself), then with each build served to it.
  const variants = [...(simd ? ['plain', 'simd'] : ['plain']), ...(servers.alt ? ['alt'] : [])];
  const pages = {};
  for (const v of variants) {
    // 'alt': the other build (--alt-dist), with the engine it picks itself.
    pages[v] = v === 'alt' ? await openTalkface(browser, servers.alt) : await openTalkface(browser, servers.web, { engine: v });
    say(`talkface page (${v} engine): loading ${c.clip.label} and ${c.photo.label}, tracking`);
    const tr = await loadAndTrack(pages[v], { photo: c.photo.file, photoPoints: c.photo.pointsFile, video: c.clip.file, videoPoints: c.clip.pointsFile });
    say(`tracked in ${tr.seconds.toFixed(1)} s`);
    pages[v].track = tr;
  }
  const own = await openTalkface(browser, servers.web);
  for (const t0 = Date.now(); own.wasm.size === 0 && Date.now() - t0 < 20000; ) await new Promise((r) => setTimeout(r, 100));
  const ownEngine = [...own.wasm];
  await own.context.close();
  const runs = Object.fromEntries([...variants, 'bare'].map((k) => [k, []]));
  const jobs = [
    ...variants.map((v) => [v, async () => exportOnce(pages[v])]),
    // Encoded at the export's size (the photo's), so that both encode the same number of pixels.
    ['bare', async () => benchPage.evaluate((a) => window.bench.transcode(a), { url: `/media/${c.clip.name}`, width: size.width, height: size.height })],
  ];
  for (let r = 0; r < o.exportRounds; r++) {
    const k = r % jobs.length;
    for (const [name, run] of [...jobs.slice(k), ...jobs.slice(0, k)]) runs[name].push(await run());
    say(`export round ${r + 1}/${o.exportRounds}: ${Object.entries(runs).map(([n, x]) => `${n} ${x[x.length - 1].fps.toFixed(1)} fps (${x[x.length - 1].codec})`).join(', ')}`);
    for (const v of variants) {
      const st = runs[v][runs[v].length - 1].stages;
      if (st) say(`  ${v} stages, ms a frame: ${Object.entries(st).map(([k, x]) => `${k} ${x.toFixed(2)}`).join(', ')}`);
    }
  }
  for (const v of variants) {
    await pages[v].context.close();
  }
  return { runs, ownEngine, variants, track: Object.fromEntries(variants.map((v) => [v, pages[v].track.seconds])) };
}

// ------------------------------------------------------------------------------------------
// Memory: a fresh browser per model, sampled while the page exports it

/**
 * A fresh browser with an on-disk profile under the system temp folder. Playwright's
 * `browser.newContext()` contexts are off the record, and there Chromium keeps the origin private
 * file system (where the export streams its WebM) in memory; with a real profile it is on disk,
 * as for a user.
 */
async function launchWithProfile() {
  const profile = mkdtempSync(join(os.tmpdir(), 'talkface-bench-profile-'));
  const context = await launchPersistent(profile, { acceptDownloads: true, viewport: { width: 1280, height: 900 } });
  return {
    context, browser: context.browser(), profile,
    close: async () => {
      await context.close().catch(() => {});
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/**
 * Tracks `model` once, then exports it `rounds` times, each with its own peak; returns the round
 * whose peak is the median, and every round's peak total.
 */
async function memoryRun(servers, c, model, rounds) {
  const run = await launchWithProfile();
  const { browser } = run;
  try {
    const tp = await openTalkface(browser, servers.web, { hookWasm: true, context: run.context });
    await loadAndTrack(tp, { photo: c.photo.file, photoPoints: c.photo.pointsFile, video: model.file, videoPoints: model.pointsFile });
    const sampler = new MemorySampler(browser, servers.web.origin);
    await sampler.open();
    await sampler.sample();
    const before = { ...sampler.peak };
    const done = [];
    for (let r = 0; r < rounds; r++) {
      sampler.peak = { js: 0, wasm: 0, total: 0, pss: 0 };
      sampler.samples = 0;
      const ex = await exportOnce(tp, async () => sampler.start(300));
      done.push({ peak: await sampler.stop(), export: ex });
      say(`memory: ${model.seconds} s model, export ${r + 1}/${rounds}: peak ${(done[r].peak.total / MB).toFixed(1)} MB`);
    }
    await sampler.close();
    const mid = [...done].sort((a, b) => a.peak.total - b.peak.total)[(done.length - 1) >> 1];
    return { before, peak: mid.peak, export: mid.export, totals: done.map((d) => d.peak.total), profileOnDisk: true };
  } finally {
    await run.close();
  }
}

/** Width and height of an image file (ffprobe), for runs without the bench page's setup. */
function imageSize(file) {
  const r = spawnSync('ffprobe', ['-v', 'error', '-select_streams', 'v:0', '-show_entries', 'stream=width,height', '-of', 'json', file], { encoding: 'utf8' });
  const s = JSON.parse(r.stdout || '{}').streams?.[0];
  if (!s) throw new Error(`ffprobe cannot read ${file}`);
  return { width: s.width, height: s.height };
}

// ------------------------------------------------------------------------------------------
// Native criterion benches (cargo bench -p talkface), short

function nativeBench() {
  const filter = 'ncc/one point 35 in 41|track/one frame 512x512, 26 points, robust|compose/512x512 open mouth';
  say('native: cargo bench -p talkface --bench tracking --bench compose (short)');
  const r = spawnSync('cargo', ['bench', '-q', '-p', 'talkface', '--bench', 'tracking', '--bench', 'compose', '--', filter,
    '--warm-up-time', '1', '--measurement-time', '3'], { cwd: ROOT, encoding: 'utf8', maxBuffer: 64 << 20 });
  if (r.status !== 0) throw new Error(`cargo bench failed: ${(r.stderr || '').slice(-2000)}`);
  const unit = { ns: 1e-6, 'µs': 1e-3, us: 1e-3, ms: 1, s: 1000 };
  const out = {};
  const re = /^(\S[^\n]*?)\s*\n?\s+time:\s+\[([\d.]+) (\S+) ([\d.]+) (\S+) ([\d.]+) (\S+)\]/gm;
  for (const m of r.stdout.matchAll(re)) out[m[1].trim()] = Number(m[4]) * unit[m[5]];
  return out;
}

// ------------------------------------------------------------------------------------------
// The table

const fmt = (v, d = 3) => (Number.isFinite(v) ? (Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 10 ? v.toFixed(1) : v.toFixed(d)) : '—');
const MB = 1 << 20;

// ------------------------------------------------------------------------------------------
// Tracking: the page's default mode (guided: Face Mesh, then NCC, frame by frame), robust, and
// the detector's own share, on the main clip; the first face detection on a fresh page

async function trackRows(browser, server, c) {
  say(`tracking ${c.clip.label} in the page: guided (the default) and robust`);
  const r = await trackBench(browser, server, {
    clips: [{ label: c.clip.label, file: c.clip.file, pointsFile: c.clip.pointsFile, reference: c.clip.label === 'd10' ? 'd10' : undefined }],
    photo: c.photo.file, modes: ['guided', 'robust'],
  });
  for (const x of r.runs) say(x.failed ? `${x.asked}: ${x.failed}` : `${x.asked}: ${x.frames} frames in ${x.seconds.toFixed(1)} s (${x.fps.toFixed(1)} frames/s)${Number.isFinite(x.mean) ? `, ${x.mean.toFixed(2)} px mean from the reference` : ''}`);
  say(`first face detection on a fresh page: ${r.first.seconds.toFixed(2)} s (${r.first.outcome})`);
  if (r.errors.length) say(`page errors: ${r.errors.join('; ')}`);
  return r;
}

function trackTable(t, clip, row) {
  const by = (m) => t.runs.find((x) => x.asked === m && !x.failed);
  const g = by('guided');
  const rb = by('robust');
  const failed = t.runs.find((x) => x.asked === 'guided' && x.failed);
  if (failed) {
    // E.g. a synthetic clip (--smoke) whose face the detector does not take for one.
    row({ id: 'track-guided', label: `Tracking ${clip}, the default mode (guided)`, unit: 'frames/s', note: `not tracked: ${failed.failed}` });
    row({ id: 'detector', label: `Face Mesh alone (TensorFlow.js wasm in the job worker)`, unit: 'frames/s', note: 'no face in the clip' });
  }
  const err = (x) => (Number.isFinite(x.mean) ? `; ${fmt(x.mean, 2)} px mean, ${fmt(x.p95, 2)} px p95 from the reference (first 300 frames)` : '');
  const st = (x) => `per frame: decode ${fmt(x.stages.decode, 2)}, detector ${fmt(x.stages.detect, 2)}, NCC ${fmt(x.stages.track, 2)} ms`;
  if (g) {
    row({ id: 'track-guided', label: `Tracking ${clip}, the default mode (guided: Face Mesh then NCC on each frame, decoding included; ${g.frames} frames in ${fmt(g.seconds, 1)} s)`,
      unit: 'frames/s', talkface: g.fps, peer: g.clipFps, peerName: 'the clip\'s own rate (real time)', ratio: g.fps / g.clipFps, ratioName: '× real time',
      target: '≥ 1× (d10 ≤ 15 s)', met: g.fps >= g.clipFps && (clip !== 'd10' || g.seconds <= 15), note: `${g.mode}${g.mode !== 'guided' ? ' (the detector could not run)' : ''}; ${st(g)}${err(g)}` });
    row({ id: 'detector', label: `Face Mesh alone (TensorFlow.js wasm in the job worker, its time within the guided track of ${clip})`, unit: 'frames/s',
      talkface: 1000 / g.stages.detect, note: `${fmt(g.stages.detect, 2)} ms a frame; ${g.found} of ${g.frames} frames with a face` });
  }
  if (rb) {
    row({ id: 'track-robust', label: `Tracking ${clip}, robust (NCC alone; ${rb.frames} frames in ${fmt(rb.seconds, 1)} s)`, unit: 'frames/s', talkface: rb.fps,
      peer: rb.clipFps, peerName: 'the clip\'s own rate (real time)', ratio: rb.fps / rb.clipFps, ratioName: '× real time', note: `${st(rb)}${err(rb)}` });
  }
  row({ id: 'first-detection', label: 'First face detection on a freshly loaded page, from the photo given to its points placed', unit: 's',
    talkface: t.first.seconds, target: '≤ 3 s', met: t.first.seconds <= 3, note: `outcome: ${t.first.outcome}` });
}

function buildRows(R, o) {
  const rows = [];
  const row = (r) => rows.push(r);
  if (R.track) trackTable(R.track, R.case.clip.label, row);
  const m = R.micro?.med;
  // The build the page runs: SIMD where the browser validates it (it does in Chromium), else plain.
  const used = (x) => (Number.isFinite(x.simd) ? x.simd : x.plain);
  const usedName = (x) => (Number.isFinite(x.simd) ? 'talkface SIMD' : 'talkface');
  if (m) {
    const i = R.micro.info;
    const win = i.robustWindows;
    const sizes = new Set();
    for (let k = 0; k < 26; k++) sizes.add(`${win[8 * k] + win[8 * k + 1] + 1}×${win[8 * k + 2] + win[8 * k + 3] + 1}`);
    for (const [id, label, agree] of [
      ['ncc-thesis', 'NCC, 26 points, 35² in 41² (thesis)', i.agreement.thesis],
      ['ncc-robust', `NCC, 26 points, the tracker's windows (${[...sizes].slice(0, 4).join(', ')}${sizes.size > 4 ? ', …' : ''}; ±${win[5]} px, sub-pixel)`, i.agreement.robust],
    ]) {
      const x = m[id];
      const ratio = x.opencv / used(x);
      row({ id, label, unit: 'ms/frame', talkface: x.plain, simd: x.simd, peer: x.opencv, peerName: 'OpenCV.js matchTemplate(TM_CCOEFF_NORMED) + minMaxLoc',
        ratio, ratioName: `OpenCV / ${usedName(x)}`, target: '≥ 3.5×', met: ratio >= 3.5,
        note: `plain build ${fmt(x.opencv / x.plain, 2)}×; same best offset as OpenCV for ${fmt(100 * agree, 1)} % of points` });
    }
    row({ id: 'track', label: 'Tracker.track, one whole frame (Robust mode, frame copied in)', unit: 'ms/frame', talkface: m.track.plain, simd: m.track.simd, note: 'head, jaw, 26 points × 3 searches, closed-mouth check' });
    const c = m.compose;
    const [x0, y0, x1, y1] = i.mouth;
    row({ id: 'compose', label: `Compositing one frame, ${i.photo.width}×${i.photo.height} photo (copy in, composeInput, output view)`, unit: 'ms/frame',
      talkface: c.plain, simd: c.simd, peer: c['opencv-remap-mouth'], peerName: `OpenCV.js remap of the mouth window ${x1 - x0}×${y1 - y0} (copy in + remap)`,
      ratio: used(c) / c['opencv-remap-mouth'], ratioName: `${usedName(c)} / remap floor`, target: '≤ 1 ms', met: used(c) <= 1 });
    row({ id: 'remap-full', label: `OpenCV.js remap of the full ${i.photo.width}×${i.photo.height} frame (copy in + remap): floor for a whole-frame warp`, unit: 'ms/frame', peer: c['opencv-remap-full'], peerName: 'OpenCV.js remap' });
  }
  if (R.export) {
    const e = R.export;
    const bare = median(e.runs.bare.map((x) => x.fps));
    const codec = e.runs.bare[0]?.codec;
    for (const v of e.variants) {
      const tf = median(e.runs[v].map((x) => x.fps));
      const mine = e.ownEngine.length === 1 && e.ownEngine[0] === v;
      const engineText = v === 'alt' ? `the build in ${o.altDist} with the engine it picks` : `${v === 'simd' ? 'SIMD' : 'plain'} engine${mine ? ' (the one the page picks)' : ' (served to the page by the bench)'}`;
      row({ id: v === 'plain' ? 'export' : `export-${v}`, label: `Export of ${R.case.clip.label} with ${R.case.photo.label}, the page's reported rate, ${engineText}`,
        unit: 'frames/s', talkface: tf, peer: bare, peerName: `bare mediabunny decode → draw → encode at the photo's size (${codec} + Opus)`, ratio: tf / bare, ratioName: 'talkface / bare',
        target: '≥ 90 %', met: tf / bare >= 0.9,
        note: `${e.runs[v][0]?.codec} + Opus; the page composites in ${fmt(median(e.runs[v].map((x) => x.composeMs)))} ms a frame; ${stagesText(e.runs[v])}; the page by itself loads the ${e.ownEngine.join('+') || '?'} engine` });
    }
  }
  if (R.memory) {
    const [s, l] = [R.memory.short, R.memory.long];
    for (const [id, x] of [['memory-short', s], ['memory-long', l]]) {
      const p = x.peak;
      const r = { id, label: `Peak memory exporting a ${x.model.seconds} s ${x.model.width}×${x.model.height} synthetic model (${x.model.frames} frames) with ${R.case.photo.label}`, unit: 'MB',
        talkface: p.total / MB, peer: p.pss / MB, peerName: 'PSS of the renderer processes (page, workers, decoders)',
        note: `JS heap incl. ArrayBuffers ${fmt(p.js / MB, 1)} MB + wasm ${fmt(p.wasm / MB, 1)} MB; the exported WebM (${fmt(x.export.bytes / MB, 1)} MB) ${x.export.sink === 'opfs'
          ? 'streamed to an OPFS file (on disk: the bench gives the browser a real profile under /tmp), no copy in the page'
          : 'is held in memory until the download'}; ${x.totals.length > 1 ? `the median of ${x.totals.length} exports (${x.totals.map((t) => fmt(t / MB, 1)).join(', ')} MB), that export` : 'export'} ${x.export.fps} fps, ${p.samples} samples${p.at
          ? `; at the peak: ${p.at.map((t) => `${t.target || "job"} ${fmt(t.js / MB, 1)} + wasm ${fmt(t.wasm / MB, 1)}`).join(', ')} MB` : ''}` };
      if (id === 'memory-long') {
        r.ratio = l.peak.total / s.peak.total;
        r.ratioName = 'long / short';
        r.target = '≤ 1.2× and < 500 MB';
        r.met = r.ratio <= 1.2 && l.peak.total < 500 * MB;
        if (l.export.sink !== 'opfs') r.note += `; without the WebM: ${fmt((l.peak.total - l.export.bytes) / MB, 1)} vs ${fmt((s.peak.total - s.export.bytes) / MB, 1)} MB, ${fmt((l.peak.total - l.export.bytes) / (s.peak.total - s.export.bytes), 2)}×`;
      }
      row(r);
    }
  }
  const w = R.wasm;
  row({ id: 'wasm-size', label: 'wasm size, gzipped (raw)', unit: 'KB', talkface: w.plain.gz / 1024, simd: w.simd.gz / 1024, note: `raw ${fmt(w.plain.raw / 1024, 1)} KB plain, ${fmt(w.simd.raw / 1024, 1)} KB SIMD` });
  if (R.native) {
    const n = R.native;
    const one = n['ncc/one point 35 in 41 (template + 49 offsets)'];
    row({ id: 'native-ncc', label: 'native: NCC 35² in 41², one point × 26 (criterion, synthetic frame)', unit: 'ms/frame', talkface: one * 26 });
    row({ id: 'native-track', label: 'native: Tracker.track 512² synthetic, Robust (criterion)', unit: 'ms/frame', talkface: n['track/one frame 512x512, 26 points, robust'] });
    row({ id: 'native-compose', label: 'native: compose 512², open mouth (criterion)', unit: 'ms/frame', talkface: n['compose/512x512 open mouth (MW0 100)'] });
  }
  return rows;
}

/** Median ms a frame of each stage of the page's export loop (web/src/job.worker.ts ExportStages). */
function stagesText(runs) {
  const st = runs.map((x) => x.stages).filter(Boolean);
  if (!st.length) return 'no stage timings';
  return `per frame: ${Object.keys(st[0]).map((k) => `${k} ${fmt(median(st.map((x) => x[k])), 2)}`).join(', ')} ms`;
}

function markdown(rows, meta) {
  const lines = [
    `# talkface bench (${meta.smoke ? 'smoke' : 'full'} run, ${meta.date})`,
    '',
    `Machine: ${meta.cpus} × ${meta.cpu}, load average ${meta.loadBefore.map((v) => v.toFixed(2)).join(' / ')} before, ${meta.loadAfter.map((v) => v.toFixed(2)).join(' / ')} after; ${meta.browser}. Inputs: ${meta.source}. Medians of ${meta.rounds} rounds (micro, ${meta.frames} frames each) and ${meta.exportRounds} export rounds, engines interleaved; memory: the median of ${meta.memoryRounds} export${meta.memoryRounds > 1 ? 's' : ''} of each model.`,
    '',
    '| measure | unit | talkface | talkface SIMD | peer / reference | ratio | target | met |',
    '|---|---|---|---|---|---|---|---|',
  ];
  for (const r of rows) {
    const peer = r.peer !== undefined ? `${fmt(r.peer)} — ${r.peerName}` : '';
    const shown = r.id.startsWith('export') ? `${fmt(100 * r.ratio, 1)} %` : `${fmt(r.ratio, 2)}${r.unit === 'MB' ? '' : '×'}`;
    const ratio = r.ratio !== undefined ? `${shown} (${r.ratioName})` : '';
    const label = r.note ? `${r.label}; ${r.note}` : r.label;
    lines.push(`| ${label} | ${r.unit} | ${r.talkface !== undefined ? fmt(r.talkface) : ''} | ${r.simd !== undefined ? fmt(r.simd) : ''} | ${peer} | ${ratio} | ${r.target || ''} | ${r.met === undefined ? '' : r.met ? 'yes' : 'NO'} |`);
  }
  return `${lines.join('\n')}\n`;
}

// ------------------------------------------------------------------------------------------

async function main() {
  const o = parseArgs(process.argv.slice(2));
  if (o.help) {
    console.log(readFileSync(fileURLToPath(import.meta.url), 'utf8').split('\n').slice(1, 13).map((l) => l.replace(/^\/\/ ?/, '')).join('\n'));
    return;
  }
  const t0 = Date.now();
  const loadBefore = os.loadavg();
  mkdirSync(CACHE, { recursive: true });
  const c = mainCase(ROOT, CACHE, o);
  say(`inputs: ${c.source}`);
  const R = { case: { source: c.source, clip: { label: c.clip.label }, photo: { label: c.photo.label } } };
  const pkg = join(ROOT, 'web/src/wasm-pkg');
  R.wasm = {};
  for (const [k, f] of [['plain', 'talkface_bg.wasm'], ['simd', 'talkface_simd_bg.wasm']]) {
    const buf = readFileSync(join(pkg, f));
    R.wasm[k] = { raw: buf.length, gz: gzipSync(buf, { level: 9 }).length };
  }
  const web = await startPreview();
  const bench = await startPreview({ config: 'bench/vite.config.mjs', env: { BENCH_MEDIA_DIR: join(CACHE, 'media') } });
  const alt = o.altDist ? await startPreview({ outDir: o.altDist }) : null;
  const servers = { web, bench, alt };
  let browser;
  try {
    browser = await launch();
    R.browser = `Chromium ${browser.version()}`;
    const bp = await openBench(browser, bench.url);
    if (o.microRun) R.micro = await micro(bp, c, o);
    const simd = R.micro ? R.micro.info.simd : await bp.evaluate(() => window.bench.simd);
    if (o.exportRun) R.export = await exportBench(browser, servers, c, o, bp, simd, R.micro ? R.micro.info.photo : imageSize(c.photo.file));
    if (o.trackRun) R.track = await trackRows(browser, servers.web, c);
    await browser.close();
    browser = null;
    if (o.memory) {
      const models = {};
      for (const [k, s] of [['short', o.shortSeconds], ['long', o.longSeconds]]) {
        say(`memory: making/using a ${s} s ${o.memW}×${o.memH} synthetic model`);
        models[k] = syntheticModel(join(CACHE, 'models'), { w: o.memW, h: o.memH, seconds: s });
      }
      R.memory = {};
      for (const k of ['short', 'long']) {
        say(`memory: exporting the ${models[k].seconds} s model`);
        const r = await memoryRun(servers, c, models[k], o.memoryRounds);
        R.memory[k] = { ...r, model: { seconds: models[k].seconds, width: models[k].width, height: models[k].height, frames: models[k].frames } };
        say(`memory ${k}: peak JS ${(r.peak.js / MB).toFixed(1)} MB + wasm ${(r.peak.wasm / MB).toFixed(1)} MB, renderers PSS ${(r.peak.pss / MB).toFixed(0)} MB`);
      }
    }
  } finally {
    if (browser) await browser.close().catch(() => {});
    await Promise.all([web.stop(), bench.stop(), alt?.stop()]);
  }
  if (o.native) R.native = nativeBench();
  const meta = {
    smoke: o.smoke, date: new Date().toISOString(), cpus: os.cpus().length, cpu: os.cpus()[0]?.model || '?',
    loadBefore, loadAfter: os.loadavg(), browser: R.browser, source: c.source, rounds: o.rounds, frames: o.frames,
    exportRounds: o.exportRounds, memoryRounds: o.memoryRounds, seconds: (Date.now() - t0) / 1000,
  };
  const rows = buildRows(R, o);
  const md = markdown(rows, meta);
  mkdirSync(o.out, { recursive: true });
  writeFileSync(join(o.out, `${o.base}.json`), `${JSON.stringify({ meta, rows, raw: R }, null, 1)}\n`);
  writeFileSync(join(o.out, `${o.base}.md`), md);
  console.log(md);
  say(`wrote ${join(o.out, `${o.base}.json`)} and .md in ${meta.seconds.toFixed(0)} s`);
}

main().catch((e) => {
  console.error(`bench: error: ${e && e.stack ? e.stack : e}`);
  process.exit(1);
});
