#!/usr/bin/env node
// Headless batch mode of talkface: runs the page (the built dist/, served by `vite preview` on
// 127.0.0.1) in headless Chromium through playwright-core, feeds it the files, tracks, exports,
// and saves the WebM (and the tracks JSON). Normally started through `npm run render`, which
// builds what is missing first (scripts/render.sh).
//
//   node scripts/render.mjs --photo P --video V [--photo-points A.face.json]
//        [--video-points B.face.json] --out OUT.webm [--tracks T.json] [--tracks-in R.json]
//        [--mode MODE] [--chrome PATH]
//
// The page judges the inputs: the CLI only checks that the files can be handed to it
// (scripts/render-inputs.mjs) and reports what the page says. The page's warnings (a photo scaled
// down, a truncated video read as far as it goes, …) are printed as `[render] warning: …` and the
// run goes on; the page's errors end it.
//
// Without a points file the page places the points itself (MediaPipe Face Mesh on the photo and
// on the video model's first frame); when it finds no face, the run stops with one line asking
// for the file.
//
// Progress goes to stdout as `[render] …` lines. Any failure prints ONE line `render: error: …`
// on stderr and exits non-zero: 2 when an input or argument is refused (by our own checks or by
// the page), 1 for anything else (no browser, the page stalled, …).

import { basename, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { findChrome, launch, startPreview } from './lib/browser.mjs';
import { InputError, checkFiles } from './render-inputs.mjs';

export const USAGE = `usage: npm run render -- --photo PHOTO --video VIDEO [--photo-points A.face.json]
         [--video-points B.face.json] --out OUT.webm [--tracks TRACKS.json]
         [--tracks-in REVIEWED.json] [--mode MODE] [--chrome PATH] [--timeout SECONDS] [--check]

  --photo PATH         the still photo (JPEG, PNG or WebP; a large one is scaled down)
  --video PATH         the video model (MP4 H.264 or WebM VP8/VP9, with or without audio)
  --photo-points PATH  the photo's 26 points (.face.json, as saved by the page);
                       without it they are placed automatically (the photo needs a face)
  --video-points PATH  the points of the video model's reference (first) frame;
                       without it they are placed automatically on that frame
  --out PATH           where to write the talking WebM (VP9/VP8 + Opus)
  --tracks PATH        also write the tracked points per frame (JSON, talkface.tracks/1)
  --tracks-in PATH     use these tracks (a tracks JSON of this video model, e.g. reviewed on the
                       page) instead of tracking; one for another clip is refused
  --mode MODE          the tracking mode of the page's "Tracking" menu: guided (default: robust
                       pulled towards the face detector's points on every frame), robust,
                       stabilized (robust with head-motion compensation, where the page has it),
                       thesis, or fixed (the thesis's fixed windows)
  --chrome PATH        the Chromium or Chrome to use (default: found on this machine)
  --timeout SECONDS    give up after this long (default 1800)
  --check              only let the page read the inputs and report; no tracking, no export`;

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
  '--tracks-in': 'tracksIn',
  '--mode': 'mode',
  '--chrome': 'chrome',
  '--timeout': 'timeout',
};
// --precheck (render.sh: check the files quietly before building) is not in the usage.
const FLAGS = { '--check': 'check', '--precheck': 'precheck', '--help': 'help', '-h': 'help' };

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
  if (o.mode !== undefined && o.tracksIn !== undefined) throw new UsageError('--mode and --tracks-in do not go together: the given tracks are used, nothing is tracked');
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

// ---------------------------------------------------------------------------------------------
// The page

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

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

/** The page's state as `recorder` saw it, plus its progress bar and `talkfaceDebug`. */
function pageSnapshot() {
  window.__talkfaceRender.look();
  const p = document.getElementById('progress');
  const dbg = window.talkfaceDebug || {};
  return {
    log: window.__talkfaceRender.log,
    state: document.body.dataset.state || '',
    progress: p ? { hidden: p.hidden || getComputedStyle(p).display === 'none', value: Number(p.value), max: Number(p.max), task: p.dataset.task || '' } : null,
    debug: { frameCount: dbg.frameCount, fps: dbg.fps, hasAudio: dbg.hasAudio },
  };
}

const outdated = (selector) => new Error(`the page has no ${selector}: is dist/ an up-to-date build of talkface?`);

/** One page being driven: its messages (warnings printed, errors thrown), its progress, waits. */
class PageDriver {
  constructor(page, o, say, deadline) {
    this.page = page;
    this.o = o;
    this.say = say;
    this.deadline = deadline;
    this.cursor = 0;
    this.lastWarning = null;
    this.lastLine = { task: '', pct: -1, t: 0 };
    this.pageErrors = [];
    page.on('pageerror', (e) => this.pageErrors.push(String(e.message || e).split('\n')[0]));
  }

  /** A fresh snapshot whose new messages have been handled (see `take`). */
  async snapshot() {
    const snap = await this.page.evaluate(pageSnapshot);
    this.take(snap);
    return snap;
  }

  /** Handles the messages since the last call: throws on an error, prints warnings. */
  take(snap) {
    const fresh = snap.log.slice(this.cursor);
    this.cursor = snap.log.length;
    for (const e of fresh) {
      if (e.kind === 'message' && e.level === 'error') throw new PageError(e.text);
      if (e.kind === 'message' && e.level === 'warning') {
        this.lastWarning = e.text;
        this.say(`warning: ${e.text}`);
      }
    }
  }

  timeLeft() {
    const left = this.deadline - Date.now();
    if (left <= 0) throw new Error(`gave up after --timeout ${this.o.timeout} s`);
    return left;
  }

  showProgress(snap) {
    const p = snap.progress;
    if (!p || p.hidden || !(p.max > 0)) return;
    const task = TASK_NAMES[p.task] || p.task || snap.state;
    const pct = Math.floor((100 * p.value) / p.max);
    const now = Date.now();
    const last = this.lastLine;
    if (task !== last.task || pct >= last.pct + 10 || (now - last.t > 5000 && pct !== last.pct)) {
      this.say(`${task} ${String(pct).padStart(3)}% (${Math.round(p.value)}/${Math.round(p.max)})`);
      this.lastLine = { task, pct, t: now };
    }
  }

  /** Waits until `done(snap)` holds; errors in #message end it, and so does no change for `stallMs`. */
  async waitFor(what, done, { stallMs = 180000 } = {}) {
    let lastChange = Date.now();
    let lastKey = '';
    for (;;) {
      this.timeLeft();
      const snap = await this.snapshot();
      this.showProgress(snap);
      if (done(snap)) return snap;
      const key = JSON.stringify([snap.state, snap.progress, snap.log.length]);
      if (key !== lastKey) {
        lastKey = key;
        lastChange = Date.now();
      }
      if (Date.now() - lastChange > stallMs) {
        const why = this.pageErrors.length ? `: ${this.pageErrors[this.pageErrors.length - 1]}` : '';
        throw new Error(`the page stalled while ${what} (nothing changed for ${Math.round(stallMs / 1000)} s, state "${snap.state}")${why}`);
      }
      await sleep(150);
    }
  }

  /** Clicks a button that starts a job; fails with the page's warning when the job does not start. */
  async start(selector, busyState, isDone, what) {
    const el = await this.page.$(selector);
    if (!el) throw outdated(selector);
    if (await el.isDisabled()) {
      const why = this.lastWarning ? `: ${this.lastWarning}` : '';
      throw new PageError(`the page cannot start ${what} yet (${selector} is disabled)${why}`);
    }
    this.lastWarning = null;
    await el.click();
    for (const t0 = Date.now(); ; await sleep(100)) {
      const snap = await this.snapshot();
      if (snap.state === busyState || isDone(snap)) return;
      if (this.lastWarning) throw new PageError(this.lastWarning);
      if (Date.now() - t0 > 15000) throw new Error(`the page did not start ${what} (state stays "${snap.state}")`);
    }
  }

  /** Gives the page a file and waits until it has reacted (a new message or state, or its
   * progress bar) and then been quiet for a moment. A page that has not wired its inputs yet
   * drops the file without a word: then the file is given again, every 2 s, six times at most.
   * A reaction counts from the first giving and is awaited for a minute: one that comes late
   * (a main thread busy for seconds) is not lost, even when the file's later givings would only
   * repeat the same message. */
  async setFile(selector, path, what) {
    const input = await this.page.$(selector);
    if (!input) throw outdated(selector);
    let seen = (await this.snapshot()).log.length;
    let reacted = false;
    let given = 0;
    let givenAt = 0;
    let quietSince = 0;
    for (const t0 = Date.now(); ; await sleep(50)) {
      this.timeLeft();
      if (!reacted && given < 6 && (given === 0 || Date.now() - givenAt > 2000)) {
        await input.setInputFiles(path);
        given++;
        givenAt = Date.now();
      }
      const snap = await this.snapshot();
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
    }
  }

  /** Without a points file: waits for the page's automatic placement on the photo / reference frame. */
  async placed(which, path, option) {
    const where = which === 'photo' ? `in ${path}` : `in the first frame of ${path}`;
    const button = `${which}-detect-button`;
    if (!(await this.page.$(`#${button}`))) throw outdated(`#${button}`);
    let st = '';
    for (const t0 = Date.now(); ; await sleep(100)) {
      this.timeLeft();
      await this.snapshot();
      st = await this.page.evaluate((id) => document.getElementById(id)?.dataset.detect ?? '', button);
      if (PLACEMENT_DONE.includes(st)) break;
      if (Date.now() - t0 > 180000) throw new Error(`the page did not finish finding the face ${where} within 180 s`);
    }
    if (st === 'none') throw new PageError(`no face found ${where}: give ${option}`);
    if (st === 'unavailable') {
      const why = /Automatic placement is not available \(([^)]*)\)/.exec(this.lastWarning || '')?.[1] || 'no face detector';
      throw new PageError(`automatic point placement is not available in this browser (${why}): give ${option}`);
    }
    this.say(`${which === 'photo' ? 'photo' : 'reference frame'}: 26 points placed automatically`);
  }

  /** The text of an element (e.g. the page's size labels), or ''. */
  text(selector) {
    return this.page.evaluate((sel) => document.querySelector(sel)?.textContent?.trim() ?? '', selector);
  }
}

/** Waits until the page has a state and is no longer loading its engine. */
async function pageUp(d) {
  await d.waitFor('starting', (s) => s.state !== '', { stallMs: 60000 });
  const loading = () => d.page.evaluate(() => /^\s*loading\b/i.test(document.getElementById('message')?.textContent || ''));
  for (const t0 = Date.now(); await loading(); await sleep(50)) {
    if (Date.now() - t0 > 60000) throw new Error('the page did not finish loading its engine within 60 s');
    await d.snapshot();
  }
}

/** Picks the tracking mode before any input (changing it later drops the tracks). */
async function chooseMode(d, mode) {
  const modes = await d.page.evaluate(() => Array.from(document.querySelectorAll('#mode-select option'), (x) => x.value));
  if (mode) {
    if (!modes.length) throw outdated('#mode-select');
    if (!modes.includes(mode)) throw new PageError(`this build of the page has no tracking mode "${mode}" (it has ${modes.join(', ')})`);
    await d.page.selectOption('#mode-select', mode);
  }
  const chosen = mode || (await d.page.evaluate(() => document.getElementById('mode-select')?.value || ''));
  if (chosen) d.say(`tracking mode ${chosen}`);
}

/** Gives the page the inputs, each after the one it depends on; `place`: wait for automatic placement. */
async function loadInputs(d, o, place) {
  await d.setFile('#photo-input', o.photo, 'photo');
  const photoDims = await d.text('#photo-dims');
  d.say(`photo ${basename(o.photo)} (${photoDims || '?'})`);
  if (o.photoPoints) await d.setFile('#photo-points-input', o.photoPoints, 'photo points');
  else if (place) await d.placed('photo', o.photo, '--photo-points');
  await d.setFile('#video-input', o.video, 'video model');
  const videoDims = await d.text('#frame-dims');
  d.say(`video model ${basename(o.video)} (${videoDims || '?'})`);
  if (o.videoPoints) await d.setFile('#video-points-input', o.videoPoints, 'video points');
  else if (place && !o.tracksIn) await d.placed('frame', o.video, '--video-points');
  if (o.tracksIn) {
    if (!(await d.page.$('#tracks-input'))) throw outdated('#tracks-input');
    await d.setFile('#tracks-input', o.tracksIn, 'tracks file');
    const s = await d.waitFor('reading the tracks file', (x) => x.state === 'tracked', { stallMs: 30000 });
    d.say(`tracks from ${basename(o.tracksIn)}: no tracking`);
    return { snap: s, photoDims, videoDims };
  }
  const snap = await d.waitFor('reading the inputs', (s) => ['ready', 'tracking', 'tracked'].includes(s.state), { stallMs: 60000 });
  return { snap, photoDims, videoDims };
}

/** Tracks (unless the page already does) and waits for the tracks. */
async function trackAll(d, mode) {
  if (mode && (await d.page.inputValue('#mode-select')) !== mode) {
    throw new Error(`the page changed its tracking mode away from "${mode}" while reading the inputs`);
  }
  const t0 = Date.now();
  const { state } = await d.snapshot();
  if (state === 'ready') await d.start('#track-button', 'tracking', (x) => x.state === 'tracked', 'tracking');
  await d.waitFor('tracking', (s) => s.state === 'tracked');
  d.say(`tracked in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
}

async function saveTracks(d, path) {
  const dl = d.page.waitForEvent('download', { timeout: 60000 });
  await d.page.click('#tracks-button');
  await (await dl).saveAs(resolve(path));
  d.say(`wrote ${path}`);
}

/** Exports and saves the WebM to `out`; returns the page's `talkfaceDebug`. */
async function exportWebm(d, out) {
  const t1 = Date.now();
  let download = null;
  let downloadErr = null;
  const ended = () => download !== null || downloadErr !== null;
  const dlp = d.page.waitForEvent('download', { timeout: 0 }).then((x) => { download = x; }, (e) => { downloadErr = e; });
  await d.start('#export-button', 'exporting', ended, 'the export');
  await d.waitFor('exporting', ended);
  await dlp;
  if (!download) throw downloadErr || new Error('the export gave no file');
  await download.saveAs(resolve(out));
  const failure = await download.failure();
  if (failure) throw new Error(`the download of the WebM failed: ${failure}`);
  const snap = await d.snapshot();
  d.say(`exported in ${((Date.now() - t1) / 1000).toFixed(1)} s`);
  return snap.debug;
}

/** Drives one render (or, with `o.check`, only the reading of the inputs) in the page. */
async function drivePage(page, o, say, deadline) {
  const d = new PageDriver(page, o, say, deadline);
  await pageUp(d);
  if (!o.tracksIn) await chooseMode(d, o.mode);
  const { snap, photoDims, videoDims } = await loadInputs(d, o, !o.check);
  if (snap.debug.frameCount) say(`${snap.debug.frameCount} frames at ${snap.debug.fps} fps`);
  if (o.check) {
    say(`inputs look fine: photo ${photoDims}, video ${videoDims}`);
    return snap.debug;
  }
  if (!o.tracksIn) await trackAll(d, o.mode);
  if (o.tracks) await saveTracks(d, o.tracks);
  return exportWebm(d, o.out);
}

// ---------------------------------------------------------------------------------------------
// The run

/** A browser context that keeps the page to its origin and away from its built-in example. */
async function pageContext(browser, origin, initScript) {
  const context = await browser.newContext({ acceptDownloads: true, viewport: { width: 1280, height: 900 } });
  // The page must not reach out; keep it to its own origin. It must not load its built-in
  // example either (that would race with our files): without the files it starts empty.
  await context.route('**/*', (route) => {
    const u = route.request().url();
    if (u.startsWith(`${origin}/example/`)) return route.abort();
    if (u.startsWith(origin) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
    return route.abort();
  });
  await context.addInitScript(recorder);
  if (initScript) await context.addInitScript(initScript);
  return context;
}

function chromeFor(o) {
  try {
    return findChrome(o.chrome);
  } catch (e) {
    throw o.chrome ? new InputError(e.message) : e;
  }
}

/** The whole run; returns the page's `talkfaceDebug` at the end. `o.initScript` (not a command-line
 * option): a function run in the page before its own scripts, as tests use to make it slow. */
export async function render(o, say = (l) => console.log(`[render] ${l}`)) {
  const started = Date.now();
  const deadline = started + o.timeout * 1000;
  checkFiles(o);
  if (o.precheck) return null;
  const chrome = chromeFor(o);
  // The server and the browser start side by side.
  const launching = launch({ chrome, headless: true });
  launching.catch(() => {}); // handled where it is awaited
  let server;
  try {
    server = await startPreview();
  } catch (e) {
    await launching.then((b) => b.close(), () => {});
    throw e;
  }
  let browser = null;
  const onSignal = () => {
    void server.stop();
    process.exit(130);
  };
  process.once('SIGINT', onSignal);
  process.once('SIGTERM', onSignal);
  try {
    try {
      browser = await launching;
    } catch (e) {
      throw new Error(`${basename(chrome)} (${chrome}) did not start: ${oneLine(e)}`);
    }
    const context = await pageContext(browser, server.origin, o.initScript);
    const page = await context.newPage();
    say(`page ${server.url} in ${basename(chrome)}`);
    await page.goto(server.url, { waitUntil: 'load', timeout: 60000 });
    const debug = await drivePage(page, o, say, deadline);
    if (o.check) return debug;
    if (debug && debug.hasAudio === false) say('the video model has no audio: the WebM is silent');
    say(`wrote ${o.out} in ${((Date.now() - started) / 1000).toFixed(1)} s`);
    return debug;
  } finally {
    process.off('SIGINT', onSignal);
    process.off('SIGTERM', onSignal);
    if (browser) await browser.close().catch(() => {});
    await server.stop();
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
