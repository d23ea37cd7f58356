#!/usr/bin/env node
// Headless batch mode of talkface: runs the page (the built dist/, served by `vite preview` on
// 127.0.0.1) in headless Chromium through playwright-core, feeds it the files, tracks, exports,
// and saves the WebM (and the tracks JSON). Normally started through `npm run render`, which
// builds what is missing first (scripts/render.sh).
//
//   node scripts/render.mjs --photo P --video V [--photo-points A.face.json]
//        [--video-points B.face.json] --out OUT.webm [--tracks T.json] [--mode MODE]
//        [--chrome PATH]
//
// Without a points file the page places the points itself (MediaPipe Face Mesh on the photo and
// on the video model's first frame); when it finds no face, the run stops with one line asking
// for the file.
//
// Progress goes to stdout as `[render] …` lines. Any failure prints ONE line `render: error: …`
// on stderr and exits non-zero: 2 when an input or argument is refused (by our own checks or by
// the page), 1 for anything else (no browser, the page stalled, …).

import { spawn } from 'node:child_process';
import { accessSync, constants, existsSync, statSync } from 'node:fs';
import { createServer } from 'node:net';
import { dirname, resolve, basename, extname } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { InputError, checkPhoto, checkVideo, checkPoints } from './render-inputs.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');

/** Whether the page places points by itself (the issue "Points that place themselves"): then
 * the point files are optional. */
export const AUTO_PLACEMENT = true;

/** Where Chromium or Chrome usually lives, in the order we try them. */
export const CHROME_CANDIDATES = [
  '/usr/bin/chromium',
  '/usr/bin/chromium-browser',
  '/usr/bin/google-chrome',
  '/usr/bin/google-chrome-stable',
  '/snap/bin/chromium',
  '/opt/google/chrome/chrome',
  '/Applications/Google Chrome.app/Contents/MacOS/Google Chrome',
  '/Applications/Chromium.app/Contents/MacOS/Chromium',
];

/** Chromium flags (TOOLCHAIN.md): no sandbox (root, containers), no GPU, no background traffic. */
const CHROME_ARGS = [
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--autoplay-policy=no-user-gesture-required',
];

export const USAGE = `usage: npm run render -- --photo PHOTO --video VIDEO [--photo-points A.face.json]
         [--video-points B.face.json] --out OUT.webm [--tracks TRACKS.json] [--mode MODE]
         [--chrome PATH] [--timeout SECONDS] [--check]

  --photo PATH         the still photo (JPEG, PNG or WebP; at most 4096×4096)
  --video PATH         the video model (MP4 H.264 or WebM VP8/VP9, with or without audio)
  --photo-points PATH  the photo's 26 points (.face.json, as saved by the page);
                       without it they are placed automatically (the photo needs a face)
  --video-points PATH  the points of the video model's reference (first) frame;
                       without it they are placed automatically on that frame
  --out PATH           where to write the talking WebM (VP9/VP8 + Opus)
  --tracks PATH        also write the tracked points per frame (JSON)
  --mode MODE          the tracking mode of the page's "Tracking" menu: guided (default: robust
                       pulled towards the face detector's points on every frame), robust,
                       stabilized (robust with head-motion compensation, where the page has it),
                       thesis, or fixed (the thesis's fixed windows)
  --chrome PATH        the Chromium or Chrome to use (default: found on this machine)
  --timeout SECONDS    give up after this long (default 1800)
  --check              only check the inputs, do not start a browser`;

export class UsageError extends InputError {}

/** Tracking modes `--mode` accepts (values of the page's `#mode-select`); a page build may lack some. */
export const MODES = ['robust', 'guided', 'stabilized', 'thesis', 'fixed'];

const OPTIONS = {
  '--photo': 'photo',
  '--video': 'video',
  '--photo-points': 'photoPoints',
  '--video-points': 'videoPoints',
  '--out': 'out',
  '--tracks': 'tracks',
  '--mode': 'mode',
  '--chrome': 'chrome',
  '--timeout': 'timeout',
};
// --skip-checks (tests: hand the files to the page unchecked) and --precheck (render.sh: check
// quietly before building) are not in the usage.
const FLAGS = { '--check': 'check', '--precheck': 'precheck', '--skip-checks': 'skipChecks', '--help': 'help', '-h': 'help' };

/** Parses the arguments (`--name value` or `--name=value`). */
export function parseArgs(argv) {
  const o = {};
  for (let i = 0; i < argv.length; i++) {
    let a = argv[i];
    let v;
    const eq = a.indexOf('=');
    if (a.startsWith('--') && eq > 0) {
      v = a.slice(eq + 1);
      a = a.slice(0, eq);
    }
    if (a in FLAGS) {
      if (v !== undefined) throw new UsageError(`${a} takes no value`);
      o[FLAGS[a]] = true;
    } else if (a in OPTIONS) {
      if (v === undefined) {
        v = argv[++i];
        if (v === undefined || (v.startsWith('--') && (v in OPTIONS || v in FLAGS))) throw new UsageError(`${a} needs a value`);
      }
      if (o[OPTIONS[a]] !== undefined) throw new UsageError(`${a} is given twice`);
      o[OPTIONS[a]] = v;
    } else {
      throw new UsageError(`unknown argument ${JSON.stringify(a)} (see --help)`);
    }
  }
  if (o.help) return o;
  if (!o.photo) throw new UsageError('--photo is required (see --help)');
  if (!o.video) throw new UsageError('--video is required (see --help)');
  if (!o.out && !o.check) throw new UsageError('--out is required (see --help)');
  if (o.mode !== undefined && !MODES.includes(o.mode)) {
    throw new UsageError(`--mode must be one of ${MODES.join(', ')}, not ${JSON.stringify(o.mode)}`);
  }
  if (o.timeout !== undefined) {
    const t = Number(o.timeout);
    if (!(t > 0)) throw new UsageError(`--timeout must be a positive number of seconds, not ${JSON.stringify(o.timeout)}`);
    o.timeout = t;
  } else {
    o.timeout = 1800;
  }
  return o;
}

function checkWritable(path, what) {
  const dir = dirname(resolve(path));
  if (!existsSync(dir)) throw new InputError(`cannot write the ${what} ${path}: the folder ${dir} does not exist`);
  try {
    accessSync(dir, constants.W_OK);
  } catch {
    throw new InputError(`cannot write the ${what} ${path}: the folder ${dir} is not writable`);
  }
  if (existsSync(path) && statSync(path).isDirectory()) throw new InputError(`cannot write the ${what} ${path}: it is a folder`);
}

/**
 * All checks that need no browser. Returns what they learnt
 * (`{ photo: {format,width,height}, video: {container,width,height,hasAudio,videoCodec} }`).
 */
export function checkInputs(o) {
  const photo = checkPhoto(o.photo);
  const video = checkVideo(o.video);
  if (o.photoPoints) checkPoints(o.photoPoints, 'photo', photo, o.photo);
  else if (!AUTO_PLACEMENT) {
    throw new InputError('--photo-points is required: automatic point placement does not exist yet (save the points from the page, "Save points")');
  }
  if (o.videoPoints) checkPoints(o.videoPoints, 'video', video, o.video);
  else if (!AUTO_PLACEMENT) {
    throw new InputError('--video-points is required: automatic point placement does not exist yet (save the points of the first frame from the page)');
  }
  if (o.out) {
    checkWritable(o.out, 'output');
    for (const input of [o.photo, o.video, o.photoPoints, o.videoPoints]) {
      if (input && resolve(input) === resolve(o.out)) throw new InputError(`--out ${o.out} would overwrite an input`);
    }
    if (extname(o.out).toLowerCase() !== '.webm') throw new InputError(`--out ${o.out} must end in .webm (the export is a WebM)`);
  }
  if (o.tracks) checkWritable(o.tracks, 'tracks file');
  return { photo, video };
}

/** The browser to drive: --chrome, $TALKFACE_CHROME / $CHROME_PATH, then the usual places. */
export function findChrome(explicit) {
  const usable = (p) => {
    try {
      accessSync(p, constants.X_OK);
      return statSync(p).isFile();
    } catch {
      return false;
    }
  };
  if (explicit) {
    if (!existsSync(explicit)) throw new InputError(`--chrome ${explicit} does not exist`);
    if (!usable(explicit)) throw new InputError(`--chrome ${explicit} is not an executable file`);
    return explicit;
  }
  for (const env of ['TALKFACE_CHROME', 'CHROME_PATH']) {
    const p = process.env[env];
    if (p && usable(p)) return p;
  }
  for (const p of CHROME_CANDIDATES) if (usable(p)) return p;
  for (const dir of (process.env.PATH || '').split(':')) {
    for (const name of ['chromium', 'chromium-browser', 'google-chrome', 'google-chrome-stable']) {
      const p = resolve(dir || '.', name);
      if (usable(p)) return p;
    }
  }
  throw new Error('no Chromium or Chrome found: install one (Debian: apt-get install chromium) or pass --chrome PATH');
}

// ---------------------------------------------------------------------------------------------
// Server and browser

function freePort() {
  return new Promise((res, rej) => {
    const s = createServer();
    s.unref();
    s.on('error', rej);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => res(port));
    });
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Starts `vite preview` on a free port of 127.0.0.1; returns `{ url, stop }`. */
async function startServer() {
  const vite = resolve(ROOT, 'node_modules/vite/bin/vite.js');
  if (!existsSync(vite)) throw new Error('vite is not installed: run bash scripts/setup.sh (or use npm run render)');
  if (!existsSync(resolve(ROOT, 'dist/index.html'))) throw new Error('dist/ is missing: run npm run build (or use npm run render, which builds it)');
  let lastErr = '';
  for (let attempt = 0; attempt < 3; attempt++) {
    const port = await freePort();
    // --bypass-lock: renders side by side (npm run eval next to npm test) each have their own port.
    const child = spawn(process.execPath, [vite, 'preview', '--host', '127.0.0.1', '--port', String(port), '--strictPort', '--bypass-lock'], {
      cwd: ROOT,
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let out = '';
    child.stdout.on('data', (d) => { out += d; });
    child.stderr.on('data', (d) => { out += d; });
    let exited = false;
    child.on('exit', () => { exited = true; });
    const stop = () => {
      if (!exited) child.kill('SIGTERM');
    };
    const url = `http://127.0.0.1:${port}/`;
    const t0 = Date.now();
    while (!exited && Date.now() - t0 < 30000) {
      try {
        const r = await fetch(url);
        if (r.ok) return { url, stop, child };
      } catch {
        // not listening yet
      }
      await sleep(100);
    }
    stop();
    lastErr = out.trim().split('\n').pop() || 'it did not answer within 30 s';
  }
  throw new Error(`vite preview did not start: ${lastErr}`);
}

/** How progress lines name the page's `#progress[data-task]`. */
const TASK_NAMES = { track: 'tracking', export: 'exporting', probe: 'reading the video', record: 'recording' };

/** An error the page reported in #message (data-level=error). */
export class PageError extends Error {}

/** States of the page's automatic placement (`#photo-detect-button[data-detect]`) that end a run. */
const PLACEMENT_DONE = ['placed', 'none', 'unavailable', 'kept'];

/** Installed before the page's scripts: records every change of #message and of the state. */
function recorder() {
  const log = [];
  let lastMsg = '';
  let lastState = '';
  const look = () => {
    const m = document.getElementById('message');
    if (m) {
      const text = (m.textContent || '').trim();
      const level = m.dataset.level || '';
      const shown = !m.hidden && text !== '';
      const key = shown ? `${level}\u0000${text}` : '';
      if (key !== lastMsg) {
        lastMsg = key;
        if (shown) log.push({ kind: 'message', level, text, t: performance.now() });
      }
    }
    const s = document.body ? document.body.dataset.state || '' : '';
    if (s !== lastState) {
      lastState = s;
      log.push({ kind: 'state', state: s, t: performance.now() });
    }
  };
  window.__talkfaceRender = { log, look };
  const start = () => {
    look();
    new MutationObserver(look).observe(document.documentElement, {
      subtree: true, childList: true, attributes: true, characterData: true,
    });
  };
  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', start);
  else start();
}

/** Drives one render in the page. `say` prints a progress line. */
async function drivePage(page, o, info, say, deadline) {
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e.message || e).split('\n')[0]));
  let cursor = 0;
  const snapshot = () => page.evaluate(() => {
    window.__talkfaceRender.look();
    const p = document.getElementById('progress');
    const dbg = window.talkfaceDebug || {};
    return {
      log: window.__talkfaceRender.log,
      state: document.body.dataset.state || '',
      progress: p ? { hidden: p.hidden || getComputedStyle(p).display === 'none', value: Number(p.value), max: Number(p.max), task: p.dataset.task || '' } : null,
      debug: { frameCount: dbg.frameCount, fps: dbg.fps, hasAudio: dbg.hasAudio },
    };
  });
  let lastWarning = null;
  /** New messages since the last call; throws on an error message, prints warnings. */
  const newEntries = (snap) => {
    const fresh = snap.log.slice(cursor);
    cursor = snap.log.length;
    for (const e of fresh) {
      if (e.kind === 'message' && e.level === 'error') throw new PageError(e.text);
      if (e.kind === 'message' && e.level === 'warning') {
        lastWarning = e.text;
        say(`warning: ${e.text}`);
      }
    }
    return fresh;
  };
  /** Clicks a button that starts a job; fails with the page's warning when the job does not start. */
  const start = async (selector, busyState, isDone, what) => {
    const el = await page.$(selector);
    if (!el) throw new Error(`the page has no ${selector}: is dist/ an up-to-date build of talkface?`);
    if (await el.isDisabled()) {
      throw new PageError(`the page cannot start ${what} yet (${selector} is disabled)${lastWarning ? `: ${lastWarning}` : ''}`);
    }
    lastWarning = null;
    await el.click();
    const t0 = Date.now();
    for (;;) {
      const snap = await snapshot();
      newEntries(snap);
      if (snap.state === busyState || isDone(snap)) return;
      if (lastWarning) throw new PageError(lastWarning);
      if (Date.now() - t0 > 15000) throw new Error(`the page did not start ${what} (state stays "${snap.state}")`);
      await sleep(100);
    }
  };
  const timeLeft = () => {
    const left = deadline - Date.now();
    if (left <= 0) throw new Error(`gave up after --timeout ${o.timeout} s`);
    return left;
  };
  let lastLine = { task: '', pct: -1, t: 0 };
  const showProgress = (snap) => {
    const p = snap.progress;
    if (!p || p.hidden || !(p.max > 0)) return;
    const task = TASK_NAMES[p.task] || p.task || snap.state;
    const pct = Math.floor((100 * p.value) / p.max);
    const now = Date.now();
    if (task !== lastLine.task || pct >= lastLine.pct + 10 || (now - lastLine.t > 5000 && pct !== lastLine.pct)) {
      say(`${task} ${String(pct).padStart(3)}% (${Math.round(p.value)}/${Math.round(p.max)})`);
      lastLine = { task, pct, t: now };
    }
  };

  /** Waits until `done(snap)` holds; errors in #message end it. Stalls end it after `stallMs`. */
  const waitFor = async (what, done, { stallMs = 180000, minMs = 0 } = {}) => {
    const t0 = Date.now();
    let lastChange = Date.now();
    let lastKey = '';
    for (;;) {
      timeLeft();
      const snap = await snapshot();
      newEntries(snap);
      showProgress(snap);
      if (Date.now() - t0 >= minMs && done(snap)) return snap;
      const key = JSON.stringify([snap.state, snap.progress, snap.log.length]);
      if (key !== lastKey) { lastKey = key; lastChange = Date.now(); }
      if (Date.now() - lastChange > stallMs) {
        const why = pageErrors.length ? `: ${pageErrors[pageErrors.length - 1]}` : '';
        throw new Error(`the page stalled while ${what} (nothing changed for ${Math.round(stallMs / 1000)} s, state "${snap.state}")${why}`);
      }
      await sleep(150);
    }
  };
  /** Gives the page a file and waits until it has reacted (a new message or state, or its
   * progress bar) and then been quiet for a moment. A page that has not wired its inputs yet
   * drops the file without a word: then the file is given again, every 2 s, six times at most.
   * A reaction counts from the first giving and is awaited for a minute: one that comes late
   * (a main thread busy for seconds) is not lost, even when the file's later givings would only
   * repeat the same message. */
  const setFile = async (selector, path, what) => {
    const input = await page.$(selector);
    if (!input) throw new Error(`the page has no ${selector}: is dist/ an up-to-date build of talkface?`);
    const first = await snapshot();
    newEntries(first);
    let seen = first.log.length;
    let reacted = false;
    let given = 0;
    let givenAt = 0;
    let quietSince = 0;
    const t0 = Date.now();
    for (;;) {
      timeLeft();
      if (!reacted && given < 6 && (given === 0 || Date.now() - givenAt > 2000)) {
        await input.setInputFiles(path);
        given++;
        givenAt = Date.now();
      }
      const snap = await snapshot();
      newEntries(snap);
      const busy = !!(snap.progress && !snap.progress.hidden);
      if (snap.log.length !== seen || busy) {
        seen = snap.log.length;
        reacted = true;
        quietSince = Date.now();
      }
      if (reacted && !busy && Date.now() - quietSince > 250) return snap;
      if (!reacted && Date.now() - t0 > 60000) {
        throw new Error(`the page does not react to the ${what} (${selector}; given ${given} times in 60 s)`);
      }
      if (Date.now() - t0 > 120000) throw new Error(`the page did not finish reading the ${what}`);
      await sleep(50);
    }
  };

  // 1. The page is up: it has a state and is no longer loading its engine.
  const loading = async () => page.evaluate(() => /^\s*loading\b/i.test(document.getElementById('message')?.textContent || ''));
  await waitFor('starting', (s) => s.state !== '', { stallMs: 60000 });
  for (const t0 = Date.now(); await loading(); ) {
    if (Date.now() - t0 > 60000) throw new Error('the page did not finish loading its engine within 60 s');
    newEntries(await snapshot());
    await sleep(50);
  }
  /** Without a points file: waits for the page's automatic placement on the photo / reference frame. */
  const placed = async (which, path, option) => {
    const where = which === 'photo' ? `in ${path}` : `in the first frame of ${path}`;
    if (!(await page.$(`#${which}-detect-button`))) {
      throw new Error(`the page has no #${which}-detect-button: is dist/ an up-to-date build of talkface?`);
    }
    const t0 = Date.now();
    let st = '';
    for (;;) {
      timeLeft();
      newEntries(await snapshot());
      st = await page.evaluate((id) => document.getElementById(id)?.dataset.detect ?? '', `${which}-detect-button`);
      if (PLACEMENT_DONE.includes(st)) break;
      if (Date.now() - t0 > 180000) throw new Error(`the page did not finish finding the face ${where} within 180 s`);
      await sleep(100);
    }
    if (st === 'none') throw new PageError(`no face found ${where}: give ${option}`);
    if (st === 'unavailable') {
      const why = /Automatic placement is not available \(([^)]*)\)/.exec(lastWarning || '')?.[1] || 'no face detector';
      throw new PageError(`automatic point placement is not available in this browser (${why}): give ${option}`);
    }
    say(`${which === 'photo' ? 'photo' : 'reference frame'}: 26 points placed automatically`);
  };

  // 1b. The tracking mode, before any input (changing it later drops the tracks).
  const modes = await page.evaluate(() => Array.from(document.querySelectorAll('#mode-select option'), (x) => x.value));
  if (o.mode) {
    if (!modes.length) throw new Error('the page has no #mode-select: is dist/ an up-to-date build of talkface?');
    if (!modes.includes(o.mode)) throw new PageError(`this build of the page has no tracking mode "${o.mode}" (it has ${modes.join(', ')})`);
    await page.selectOption('#mode-select', o.mode);
  }
  const mode = o.mode || (await page.evaluate(() => document.getElementById('mode-select')?.value || ''));
  if (mode) say(`tracking mode ${mode}`);

  // 2. The inputs, each after the one it depends on.
  say(`photo ${basename(o.photo)} (${info.photo ? `${info.photo.width}×${info.photo.height}` : '?'})`);
  await setFile('#photo-input', o.photo, 'photo');
  if (o.photoPoints) await setFile('#photo-points-input', o.photoPoints, 'photo points');
  else await placed('photo', o.photo, '--photo-points');
  say(`video model ${basename(o.video)} (${info.video ? `${info.video.width}×${info.video.height} ${info.video.videoCodec}${info.video.hasAudio ? ' with audio' : ', no audio'}` : '?'})`);
  await setFile('#video-input', o.video, 'video model');
  if (o.videoPoints) await setFile('#video-points-input', o.videoPoints, 'video points');
  else await placed('frame', o.video, '--video-points');
  let snap = await waitFor('reading the inputs', (s) => ['ready', 'tracking', 'tracked'].includes(s.state), { stallMs: 60000 });
  if (snap.debug.frameCount) say(`${snap.debug.frameCount} frames at ${snap.debug.fps} fps`);
  // 3. Tracking.
  if (o.mode && (await page.inputValue('#mode-select')) !== o.mode) {
    throw new Error(`the page changed its tracking mode away from "${o.mode}" while reading the inputs`);
  }
  const t0 = Date.now();
  if (snap.state === 'ready') await start('#track-button', 'tracking', (x) => x.state === 'tracked', 'tracking');
  snap = await waitFor('tracking', (s) => s.state === 'tracked');
  say(`tracked in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  // 4. The tracks.
  if (o.tracks) {
    const dl = page.waitForEvent('download', { timeout: 60000 });
    await page.click('#tracks-button');
    await (await dl).saveAs(resolve(o.tracks));
    say(`wrote ${o.tracks}`);
  }
  // 5. Export.
  const t1 = Date.now();
  let download = null;
  let downloadErr = null;
  const dlp = page.waitForEvent('download', { timeout: 0 }).then((d) => { download = d; }, (e) => { downloadErr = e; });
  await start('#export-button', 'exporting', () => download !== null || downloadErr !== null, 'the export');
  await waitFor('exporting', () => download !== null || downloadErr !== null);
  await dlp;
  if (!download) throw downloadErr || new Error('the export gave no file');
  await download.saveAs(resolve(o.out));
  const failure = await download.failure();
  if (failure) throw new Error(`the download of the WebM failed: ${failure}`);
  snap = await snapshot();
  newEntries(snap);
  say(`exported in ${((Date.now() - t1) / 1000).toFixed(1)} s`);
  return snap.debug;
}

/** The whole run; returns the page's `talkfaceDebug` at the end. `o.initScript` (not a command-line
 * option): a function run in the page before its own scripts, as tests use to make it slow. */
export async function render(o, say = (l) => console.log(`[render] ${l}`)) {
  const started = Date.now();
  const deadline = started + o.timeout * 1000;
  const info = o.skipChecks ? { photo: null, video: null } : checkInputs(o);
  if (o.precheck) return null;
  if (o.check) {
    say(`inputs look fine: photo ${info.photo.width}×${info.photo.height} ${info.photo.format}, video ${info.video.width}×${info.video.height} ${info.video.container} ${info.video.videoCodec}${info.video.hasAudio ? ' with audio' : ', no audio'}`);
    return null;
  }
  const chrome = findChrome(o.chrome);
  let chromium;
  try {
    ({ chromium } = await import('playwright-core'));
  } catch {
    throw new Error('playwright-core is not installed: run bash scripts/setup.sh (or use npm run render)');
  }
  // The server and the browser start side by side.
  const launching = chromium.launch({ executablePath: chrome, headless: true, args: CHROME_ARGS });
  launching.catch(() => {}); // handled where it is awaited
  let server;
  try {
    server = await startServer();
  } catch (e) {
    await launching.then((b) => b.close(), () => {});
    throw e;
  }
  let browser = null;
  const cleanup = async () => {
    if (browser) await browser.close().catch(() => {});
    browser = null;
    server.stop();
  };
  const onSignal = () => {
    server.stop();
    process.exit(130);
  };
  process.once('SIGINT', onSignal);
  process.once('SIGTERM', onSignal);
  process.once('exit', server.stop); // a backstop: never leave the server running
  try {
    try {
      browser = await launching;
    } catch (e) {
      throw new Error(`${basename(chrome)} (${chrome}) did not start: ${oneLine(e)}`);
    }
    const context = await browser.newContext({ acceptDownloads: true, viewport: { width: 1280, height: 900 } });
    // The page must not reach out; keep it to its own origin.
    const origin = new URL(server.url).origin;
    // The page must not reach out; keep it to its own origin. It must not load its built-in
    // example either (that would race with our files): without the files it starts empty.
    await context.route('**/*', (route) => {
      const u = route.request().url();
      if (u.startsWith(`${origin}/example/`)) return route.abort();
      if (u.startsWith(origin) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
      return route.abort();
    });
    await context.addInitScript(recorder);
    if (o.initScript) await context.addInitScript(o.initScript);
    const page = await context.newPage();
    say(`page ${server.url} in ${basename(chrome)}`);
    await page.goto(server.url, { waitUntil: 'load', timeout: 60000 });
    const debug = await drivePage(page, o, info, say, deadline);
    if (debug && debug.hasAudio === false) say('the video model has no audio: the WebM is silent');
    say(`wrote ${o.out} in ${((Date.now() - started) / 1000).toFixed(1)} s`);
    return debug;
  } finally {
    process.off('SIGINT', onSignal);
    process.off('SIGTERM', onSignal);
    process.off('exit', server.stop);
    await cleanup();
  }
}

/** One line, no stack: the message of the error, first line only. */
export function oneLine(e) {
  const msg = String((e && e.message) || e).split('\n').map((l) => l.trim()).filter(Boolean)[0] || 'unknown failure';
  return msg.replace(/^(page\.|locator\.|browserType\.|elementHandle\.)\w+: /, '');
}

async function main() {
  let o;
  try {
    o = parseArgs(process.argv.slice(2));
  } catch (e) {
    process.stderr.write(`render: error: ${oneLine(e)}\n`);
    return 2;
  }
  if (o.help) {
    console.log(USAGE);
    return 0;
  }
  try {
    await render(o);
    return 0;
  } catch (e) {
    process.stderr.write(`render: error: ${oneLine(e)}\n`);
    return e instanceof InputError || e instanceof PageError ? 2 : 1;
  }
}

if (process.argv[1] && import.meta.url === pathToFileURL(resolve(process.argv[1])).href) {
  main().then((code) => process.exit(code));
}
