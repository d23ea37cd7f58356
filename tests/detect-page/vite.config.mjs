// Builds the detector's test page (tests/detect-accuracy.test.mjs) into the folder given with --outDir.
import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';

export default defineConfig({
  root: fileURLToPath(new URL('.', import.meta.url)),
  base: './',
  publicDir: fileURLToPath(new URL('../../public', import.meta.url)),
  logLevel: 'warn',
  build: { emptyOutDir: true, target: 'es2022' },
});
