// Golden test of the page: the built-in example, as the page opens on it (its photo, its video
// model, its two points files, tracked `robust` by the page itself), exported to WebM; the
// decoded video frames, the decoded audio and the tracks JSON must hash to the values below.
//
// The WebM bytes themselves are not compared: the muxer writes a few bytes that differ from run
// to run. The VP9 stream and the Opus stream are the same each run, so their decoded frames (in
// the stream's own pixel format, no colour conversion) and samples are what is hashed.
//
// A change here means the page's output changed. If that change is meant, the new hashes are
// printed by the failing assertion.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { chromePath, ROOT, usePage } from './helpers/browser.mjs';
import { haveFfmpeg, probe } from './helpers/media.mjs';
import { waitState } from './helpers/page.mjs';

/** The example's export: 133 frames of 512×512 VP9 (yuv420p), Opus audio. */
const GOLDEN = {
  frames: 133,
  video: 'cfa413cec42d0da3',
  audio: '9b7db6f8437bd6f4',
  tracks: 'd9ed8c1393ff6622',
};

const missing = !chromePath() ? 'no Chromium (apt-get install chromium)'
  : !haveFfmpeg() ? 'no ffmpeg/ffprobe (apt-get install ffmpeg)'
    : !existsSync(join(ROOT, 'dist', 'example', 'model.webm')) ? 'no built-in example in dist/' : null;

const hash = (b) => createHash('sha256').update(b).digest('hex').slice(0, 16);
const decoded = (file, args) => execFileSync('ffmpeg', ['-v', 'error', '-i', file, ...args, '-'], { maxBuffer: 1 << 30 });

const env = usePage('talkface-golden-', { skip: Boolean(missing) });

test('the built-in example exports the same frames, sound and tracks', { skip: missing ?? false, timeout: 600000 }, async () => {
  const context = await env.browser.newContext({ viewport: { width: 1280, height: 860 }, acceptDownloads: true });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(env.server.url);
  await page.waitForFunction(() => !document.querySelector('#example-banner').hidden, null, { timeout: 60000 });
  await waitState(page, 'tracked', 180000);

  const tracksPath = join(env.dir, 'tracks.json');
  const [t] = await Promise.all([page.waitForEvent('download', { timeout: 30000 }), page.click('#tracks-button')]);
  await t.saveAs(tracksPath);

  const webm = join(env.dir, 'example.webm');
  const [d] = await Promise.all([page.waitForEvent('download', { timeout: 300000 }), page.click('#export-button')]);
  await d.saveAs(webm);
  await waitState(page, 'tracked');
  assert.deepEqual(errors, []);
  await context.close();

  const p = probe(webm);
  assert.equal(p.video.codec, 'vp9');
  const got = {
    frames: p.video.frames,
    video: hash(decoded(webm, ['-map', '0:v', '-f', 'rawvideo'])),
    audio: hash(decoded(webm, ['-map', '0:a', '-f', 's16le'])),
    tracks: hash(readFileSync(tracksPath)),
  };
  assert.deepEqual(got, GOLDEN, `the example's export changed: ${JSON.stringify(got)}`);
});
