// The eval's harness page (eval/page), built by scripts/eval.mjs into .cache/eval-dist and served
// on 127.0.0.1: it runs the page's own detector (web/src/detect) on frames handed to it.
import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';

export default defineConfig({
  root: fileURLToPath(new URL('.', import.meta.url)),
  base: './',
  // The detector's models (public/models/facemesh) are served from the app's public folder.
  publicDir: fileURLToPath(new URL('../../public', import.meta.url)),
  logLevel: 'warn',
  build: { emptyOutDir: true, target: 'es2022' },
});
