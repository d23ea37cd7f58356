// The bench page (bench/index.html), built into .cache/bench-dist and served by `vite preview`
// on 127.0.0.1 (scripts/bench.sh → bench/run.mjs). Cross-origin isolated (COOP/COEP) so that
// performance.now() has 5 µs resolution rather than 100 µs. Two files are served from disk
// rather than bundled: /opencv.js (node_modules/@techstark/opencv-js, 13 MB, loaded by a classic
// worker with importScripts) and /media/* (the clips and photos the run prepared in
// .cache/bench/media, fixtures included by symlink).
import { createReadStream, existsSync, statSync } from 'node:fs';
import { dirname, extname, join, normalize, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vite';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const OPENCV = join(ROOT, 'node_modules/@techstark/opencv-js/dist/opencv.js');
const MEDIA = process.env.BENCH_MEDIA_DIR || join(ROOT, '.cache/bench/media');
const TYPES = {
  '.js': 'text/javascript', '.mp4': 'video/mp4', '.webm': 'video/webm', '.png': 'image/png',
  '.jpg': 'image/jpeg', '.json': 'application/json',
};
const ISOLATION = { 'Cross-Origin-Opener-Policy': 'same-origin', 'Cross-Origin-Embedder-Policy': 'require-corp' };

function sendFile(res, file) {
  res.setHeader('Content-Type', TYPES[extname(file)] || 'application/octet-stream');
  res.setHeader('Content-Length', String(statSync(file).size));
  res.setHeader('Cross-Origin-Resource-Policy', 'same-origin');
  for (const [k, v] of Object.entries(ISOLATION)) res.setHeader(k, v);
  createReadStream(file).pipe(res);
}

function files() {
  const handler = (req, res, next) => {
    const url = new URL(req.url, 'http://x');
    if (url.pathname === '/opencv.js') return sendFile(res, OPENCV);
    if (url.pathname.startsWith('/media/')) {
      const rel = normalize(decodeURIComponent(url.pathname.slice('/media/'.length)));
      const file = join(MEDIA, rel);
      if (rel.startsWith('..') || !file.startsWith(MEDIA) || !existsSync(file)) {
        res.statusCode = 404;
        return res.end('not found');
      }
      return sendFile(res, file);
    }
    next();
  };
  return {
    name: 'bench-files',
    configureServer(s) {
      s.middlewares.use(handler);
    },
    configurePreviewServer(s) {
      s.middlewares.use(handler);
    },
  };
}

export default defineConfig({
  root: join(ROOT, 'bench'),
  base: '/',
  publicDir: join(ROOT, 'bench/public'),
  logLevel: 'warn',
  plugins: [files()],
  build: { outDir: join(ROOT, '.cache/bench-dist'), emptyOutDir: true, target: 'es2022', minify: true },
  worker: { format: 'es' },
  server: { headers: ISOLATION, fs: { allow: [ROOT] } },
  preview: { headers: ISOLATION },
});
