// Node side of the eval's measuring: the harness page (eval/page, built into .cache/eval-dist)
// served on 127.0.0.1 with the frame being measured at `/frame`, driven in headless Chromium, and
// ffmpeg decoding media to raw RGBA one frame at a time (streamed, never a whole clip in memory).
import { spawn, execFileSync } from 'node:child_process';
import { join } from 'node:path';

import { launch, serveStatic } from '../scripts/lib/browser.mjs';

/** Builds the harness page into `outDir` with the project's Vite. */
export function buildHarness(root, outDir) {
  execFileSync(process.execPath, [join(root, 'node_modules/vite/bin/vite.js'), 'build', '--config',
    join(root, 'eval/page/vite.config.mjs'), '--outDir', outDir, '--logLevel', 'error'], { stdio: ['ignore', 'ignore', 'inherit'] });
}

/**
 * Starts the server and the browser. `detectSequence(frames, w, h, opts)` hands the RGBA frames
 * of an (async) iterable to the page's detector (web/src/detect), the first searched anew, the
 * others tracked, and resolves to one result per frame, in the frame's pixels:
 * `{ found, points (52), anchors (6: nose, left and right outer eye corner), box, ms }`.
 */
export async function startHarness(dist, chrome) {
  let source = null;
  /** `/next`: the next frame of the sequence being measured (204 at its end). */
  const next = (req, res, u) => {
    if (u.pathname !== '/next') return false;
    if (!source) {
      res.writeHead(404);
      res.end();
      return true;
    }
    source.next().then(({ value, done }) => {
      if (done) {
        res.writeHead(204);
        res.end();
        return;
      }
      res.writeHead(200, { 'content-type': 'application/octet-stream', 'content-length': value.length, 'cache-control': 'no-store' });
      res.end(value);
    }, (e) => {
      source.error = e;
      res.writeHead(500);
      res.end();
    });
    return true;
  };
  const server = await serveStatic([['/', dist]], next);
  const { origin } = server;
  let browser;
  try {
    browser = await launch({ chrome });
    const context = await browser.newContext();
    await context.route('**/*', (route) => (route.request().url().startsWith(`${origin}/`) ? route.continue() : route.abort()));
    const page = await context.newPage();
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(String(e.message || e).split('\n')[0]));
    page.on('dialog', (d) => d.dismiss());
    await page.goto(`${origin}/`, { timeout: 60000 });
    await page.waitForFunction(() => window.evalPage !== undefined, null, { timeout: 60000 });
    await page.evaluate(() => window.evalPage.init());
    return {
      async detectSequence(frames, w, h, { maxSide = 640, chunk = 60, onProgress } = {}) {
        const it = frames[Symbol.asyncIterator] ? frames[Symbol.asyncIterator]() : frames[Symbol.iterator]();
        source = { next: () => Promise.resolve(it.next()), error: null };
        const results = [];
        try {
          for (let first = true; ; first = false) {
            let r;
            try {
              r = await page.evaluate(([a, b, c, d, e]) => window.evalPage.detectMany(a, b, c, d, e), [w, h, chunk, !first, maxSide]);
            } catch (e) {
              throw source.error || new Error(`the harness page failed: ${String(e.message || e).split('\n')[0]}`);
            }
            results.push(...r.results);
            onProgress?.(results.length);
            if (r.ended) break;
          }
          if (source.error) throw source.error;
          return results;
        } finally {
          source = null;
          await it.return?.();
        }
      },
      pageErrors,
      async close() {
        await browser.close().catch(() => {});
        server.close();
      },
    };
  } catch (e) {
    await browser?.close().catch(() => {});
    server.close();
    throw e;
  }
}

/**
 * The frames of `file` as RGBA buffers of `w`×`h` (scaled by ffmpeg if the file's size differs),
 * in decoding order, every coded frame once (no frame-rate conversion). The same buffer is
 * reused: use it before asking for the next. `maxFrames` stops early.
 */
export async function* rgbaFrames(file, w, h, maxFrames = 0) {
  const args = ['-v', 'error', '-nostdin', '-i', file, '-map', '0:v:0'];
  if (maxFrames > 0) args.push('-frames:v', String(maxFrames));
  args.push('-fps_mode', 'passthrough', '-f', 'rawvideo', '-pix_fmt', 'rgba', '-s', `${w}x${h}`, '-sws_flags', 'bicubic', '-');
  const p = spawn('ffmpeg', args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let err = '';
  p.stderr.on('data', (d) => { err += d; });
  const exited = new Promise((r) => p.on('close', (code) => r(code)));
  const size = w * h * 4;
  const buf = Buffer.alloc(size);
  let fill = 0;
  let n = 0;
  let done = false;
  try {
    for await (const chunk of p.stdout) {
      let off = 0;
      while (off < chunk.length) {
        const k = Math.min(size - fill, chunk.length - off);
        chunk.copy(buf, fill, off, off + k);
        fill += k;
        off += k;
        if (fill === size) {
          fill = 0;
          n++;
          yield buf;
        }
      }
    }
    done = true;
  } finally {
    if (!done) p.kill('SIGTERM');
  }
  const code = await exited;
  if (done && code !== 0) throw new Error(`ffmpeg could not decode ${file}: ${err.trim().split('\n').pop() || `exit ${code}`}`);
  if (done && n === 0) throw new Error(`ffmpeg found no video frames in ${file}`);
}

/** One still image (the photo) as RGBA at `w`×`h`. */
export function rgbaImage(file, w, h) {
  const buf = execFileSync('ffmpeg', ['-v', 'error', '-nostdin', '-i', file, '-frames:v', '1', '-f', 'rawvideo', '-pix_fmt', 'rgba',
    '-s', `${w}x${h}`, '-sws_flags', 'bicubic', '-'], { maxBuffer: w * h * 4 + 1024 });
  if (buf.length !== w * h * 4) throw new Error(`ffmpeg gave ${buf.length} bytes for ${file}, expected ${w * h * 4}`);
  return buf;
}

/** `{ width, height, frames, fps }` of the first video stream, frames counted by decoding. */
export function probeVideo(file) {
  const out = execFileSync('ffprobe', ['-v', 'error', '-select_streams', 'v:0', '-count_frames', '-show_entries',
    'stream=width,height,nb_read_frames,avg_frame_rate,r_frame_rate', '-of', 'json', file], { encoding: 'utf8' });
  const s = JSON.parse(out).streams?.[0];
  if (!s) throw new Error(`${file} has no video stream`);
  const rate = (r) => {
    const [a, b] = String(r || '0/1').split('/').map(Number);
    return b > 0 ? a / b : 0;
  };
  return { width: s.width, height: s.height, frames: Number(s.nb_read_frames), fps: rate(s.avg_frame_rate) || rate(s.r_frame_rate) };
}

/** Copies a square (or any) region `x, y, w, h` out of an RGBA frame of width `fw` into `out`. */
export function cropInto(src, fw, x, y, w, h, out) {
  for (let r = 0; r < h; r++) src.copy(out, r * w * 4, ((y + r) * fw + x) * 4, ((y + r) * fw + x + w) * 4);
  return out;
}
