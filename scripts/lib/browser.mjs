// Headless Chromium, free ports and local servers, shared by `npm run render`, the eval, the
// bench and the browser tests. Chromium is the machine's own (Debian's /usr/bin/chromium or
// another found below), driven through playwright-core; no browser is ever downloaded.
import { spawn } from 'node:child_process';
import { accessSync, constants, createReadStream, existsSync, statSync } from 'node:fs';
import http from 'node:http';
import { createServer } from 'node:net';
import { dirname, extname, join, normalize, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');

/** Flags for every launch: no sandbox (root, containers), no GPU, no background traffic. */
export const CHROME_FLAGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--autoplay-policy=no-user-gesture-required',
];

/** Where Chromium or Chrome usually lives, in the order they are tried. */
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

function executable(p) {
  try {
    accessSync(p, constants.X_OK);
    return statSync(p).isFile();
  } catch {
    return false;
  }
}

/** The browser to drive: $TALKFACE_CHROME, $CHROME_PATH or $CHROME, the usual places, then $PATH; null when none. */
export function chromePath() {
  for (const env of ['TALKFACE_CHROME', 'CHROME_PATH', 'CHROME']) {
    const p = process.env[env];
    if (p && executable(p)) return p;
  }
  for (const p of CHROME_CANDIDATES) if (executable(p)) return p;
  for (const dir of (process.env.PATH || '').split(':')) {
    for (const name of ['chromium', 'chromium-browser', 'google-chrome', 'google-chrome-stable']) {
      const p = resolve(dir || '.', name);
      if (executable(p)) return p;
    }
  }
  return null;
}

/** `explicit` when given and executable, else `chromePath()`; throws when there is none. */
export function findChrome(explicit) {
  if (explicit) {
    if (!existsSync(explicit)) throw new Error(`--chrome ${explicit} does not exist`);
    if (!executable(explicit)) throw new Error(`--chrome ${explicit} is not an executable file`);
    return explicit;
  }
  const p = chromePath();
  if (!p) throw new Error('no Chromium or Chrome found: install one (Debian: apt-get install chromium) or pass --chrome PATH');
  return p;
}

async function playwright() {
  try {
    return (await import('playwright-core')).chromium;
  } catch {
    throw new Error('playwright-core is not installed: run bash scripts/setup.sh');
  }
}

/** Launches Chromium with `CHROME_FLAGS` and `args`; `chrome` picks the executable. */
export async function launch({ chrome, args = [], ...options } = {}) {
  const chromium = await playwright();
  return chromium.launch({ executablePath: findChrome(chrome), ...options, args: [...CHROME_FLAGS, ...args] });
}

/** Like `launch`, with an on-disk profile in `profile` (returns a persistent BrowserContext). */
export async function launchPersistent(profile, { chrome, args = [], ...options } = {}) {
  const chromium = await playwright();
  return chromium.launchPersistentContext(profile, { executablePath: findChrome(chrome), ...options, args: [...CHROME_FLAGS, ...args] });
}

/** A TCP port on 127.0.0.1 that nothing listens on right now. */
export function freePort() {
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

/**
 * Starts `vite preview` of the built page (dist/, or `outDir`; or what the vite `config` builds)
 * on a free port of 127.0.0.1; the server is the vite process itself, so stopping it really stops
 * it, and it never outlives this process. `env` goes to its environment. Resolves to
 * `{ url, origin, port, stop() }`.
 */
export async function startPreview({ outDir, config, env = {}, timeoutMs = 30000 } = {}) {
  const vite = join(ROOT, 'node_modules/vite/bin/vite.js');
  if (!existsSync(vite)) throw new Error('vite is not installed: run bash scripts/setup.sh');
  if (!config && !existsSync(join(outDir ? resolve(ROOT, outDir) : join(ROOT, 'dist'), 'index.html'))) {
    throw new Error(`${outDir ?? 'dist/'} is missing: build the page first (node_modules/.bin/vite build, or npm run build)`);
  }
  const port = await freePort();
  const args = [...(config ? ['--config', config] : []), ...(outDir ? ['--outDir', outDir] : [])];
  // --bypass-lock: servers side by side (npm run eval next to npm test) each have their own port.
  const child = spawn(process.execPath, [vite, 'preview', ...args,
    '--host', '127.0.0.1', '--port', String(port), '--strictPort', '--bypass-lock'], {
    cwd: ROOT, stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, ...env },
  });
  const kill = () => child.exitCode === null && child.signalCode === null && child.kill('SIGKILL');
  process.once('exit', kill);
  let log = '';
  child.stdout.on('data', (d) => (log += d));
  child.stderr.on('data', (d) => (log += d));
  const url = `http://127.0.0.1:${port}/`;
  const stop = () => new Promise((done) => {
    process.off('exit', kill);
    if (child.exitCode !== null || child.signalCode !== null) return done();
    child.once('exit', () => done());
    child.kill('SIGTERM');
    setTimeout(kill, 3000).unref();
  });
  const lastLine = () => log.trim().split('\n').pop() || 'no output';
  for (const t0 = Date.now(); ;) {
    if (child.exitCode !== null) {
      process.off('exit', kill);
      throw new Error(`vite preview exited: ${lastLine()}`);
    }
    try {
      if ((await fetch(url)).ok) break;
    } catch {
      // not listening yet
    }
    if (Date.now() - t0 > timeoutMs) {
      await stop();
      throw new Error(`vite preview did not start within ${timeoutMs / 1000} s: ${lastLine()}`);
    }
    await sleep(100);
  }
  return { url, origin: new URL(url).origin, port, stop };
}

const TYPES = {
  '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.css': 'text/css', '.json': 'application/json',
  '.png': 'image/png', '.jpg': 'image/jpeg', '.data': 'application/octet-stream',
};

/**
 * A static file server on a free port of 127.0.0.1: `routes` is `[[urlPrefix, folder], …]`, the
 * first matching prefix wins (`/` serves index.html). `handle(req, res, url)` is asked first and
 * returns true when it answered. Resolves to `{ origin, close() }`.
 */
export async function serveStatic(routes, handle = () => false) {
  const server = http.createServer((req, res) => {
    const u = new URL(req.url, 'http://x');
    if (handle(req, res, u)) return;
    const path = decodeURIComponent(u.pathname);
    let file = null;
    for (const [prefix, dir] of routes) {
      if (!path.startsWith(prefix)) continue;
      const rest = path.slice(prefix.length);
      const rel = rest ? normalize(rest).replace(/^[/\\]+/, '') : 'index.html';
      file = resolve(dir, rel);
      if (!file.startsWith(resolve(dir))) file = null;
      break;
    }
    if (!file || !existsSync(file) || !statSync(file).isFile()) {
      res.writeHead(404);
      res.end();
      return;
    }
    res.writeHead(200, { 'content-type': TYPES[extname(file)] ?? 'application/octet-stream' });
    createReadStream(file).pipe(res);
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  return { origin: `http://127.0.0.1:${server.address().port}`, close: () => server.close() };
}
