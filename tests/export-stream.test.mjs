// The export streams its WebM to a file in the origin private file system (OPFS) instead of
// holding it in memory, and the download is that disk-backed file. Checked here: the download is
// complete (ffprobe: codecs, frame count, duration, audio), it is the file the worker wrote, the
// next export deletes the previous file, and cancelling an export deletes its partial file.
import assert from 'node:assert/strict';
import { statSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';

import { chromePath, usePage } from './helpers/browser.mjs';
import { decodeErrors, haveFfmpeg, probe } from './helpers/media.mjs';
import { drawBox, message, state, waitMessage, waitState } from './helpers/page.mjs';
import { writeClip, writePhoto } from './helpers/synthetic.mjs';

const missing = !chromePath() ? 'no Chromium (apt-get install chromium)' : !haveFfmpeg() ? 'no ffmpeg/ffprobe (apt-get install ffmpeg)' : null;


/** Names in the page's export folder (web/src/export/export-store.ts EXPORT_DIR), read in the page. */
function exportFiles(page) {
  return page.evaluate(async () => {
    const root = await navigator.storage.getDirectory();
    let d;
    try {
      d = await root.getDirectoryHandle('talkface-exports');
    } catch {
      return [];
    }
    const names = [];
    for await (const [name] of d) names.push(name);
    return names.sort();
  });
}

/** A fresh page without the built-in example, with a photo and a clip loaded, boxed and tracked. */
async function ready({ frames, container }) {
  const photoFile = join(env.dir, `p-${frames}.png`);
  const clipFile = join(env.dir, `c-${frames}.${container}`);
  const photo = await writePhoto(photoFile, 320, 384);
  const clip = await writeClip(clipFile, { frames, container });
  const context = await env.browser.newContext({ viewport: { width: 1280, height: 860 }, acceptDownloads: true });
  await context.route('**/example/**', (r) => r.abort());
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(env.server.url);
  await page.waitForFunction(() => /Drop a photo/.test(document.querySelector('#message').textContent), null, { timeout: 60000 });
  await page.setInputFiles('#photo-input', photoFile);
  await waitMessage(page, /Photo .* loaded/);
  await page.setInputFiles('#video-input', clipFile);
  await page.waitForFunction(() => window.talkfaceDebug, null, { timeout: 60000 });
  await drawBox(page, '#frame-box-button', '#frame-canvas', clip.w, clip.h, clip.lips);
  await drawBox(page, '#photo-box-button', '#photo-canvas', 320, 384, photo.lips);
  await page.click('#track-button');
  await waitState(page, 'tracked', 180000);
  return { context, page, errors, clipFile, clip };
}

async function exportOnce(page, out) {
  const [d] = await Promise.all([page.waitForEvent('download', { timeout: 300000 }), page.click('#export-button')]);
  await d.saveAs(out);
  await waitState(page, 'tracked');
  assert.match((await message(page)).text, /Downloaded/);
  return page.evaluate(() => window.talkfaceDebug.lastExport);
}

const env = usePage('talkface-stream-', { skip: Boolean(missing) });

describe('streamed export (OPFS)', { skip: missing ?? false }, () => {
  test('the download is the complete file the worker streamed to disk; the next export deletes it', async () => {
    const { context, page, errors, clipFile } = await ready({ frames: 90, container: 'mp4' });
    const out1 = join(env.dir, 'one.webm');
    const x1 = await exportOnce(page, out1);
    assert.equal(x1.sink, 'opfs', 'written to OPFS, not kept in memory');
    assert.equal(x1.copyFallback, null, 'frames copied with VideoFrame.copyTo, no canvas');
    assert.ok(x1.outName, 'the export file has a name');
    // Kept for the download meanwhile; the download is exactly that file.
    assert.deepEqual(await exportFiles(page), [x1.outName]);
    assert.equal(statSync(out1).size, x1.bytes);
    const got = probe(out1);
    const want = probe(clipFile);
    assert.match(got.format, /webm|matroska/);
    assert.ok(['vp9', 'vp8'].includes(got.video.codec), `video codec ${got.video.codec}`);
    assert.equal(got.video.width, 320);
    assert.equal(got.video.height, 384);
    assert.ok(Math.abs(got.video.frames - want.video.frames) <= 1, `frames ${got.video.frames} vs ${want.video.frames}`);
    assert.ok(Math.abs(got.duration - want.duration) <= 1 / 30 + 0.01, `duration ${got.duration} vs ${want.duration}`);
    assert.equal(got.audio?.codec, 'opus');
    // Every packet decodes (the encoder's ring never hands out a frame's bytes twice).
    assert.equal(decodeErrors(out1), '');

    // A second export replaces the first file (its download is long done).
    const out2 = join(env.dir, 'two.webm');
    const x2 = await exportOnce(page, out2);
    assert.notEqual(x2.outName, x1.outName);
    await page.waitForFunction(async (keep) => {
      const d = await (await navigator.storage.getDirectory()).getDirectoryHandle('talkface-exports');
      const names = [];
      for await (const [name] of d) names.push(name);
      return names.length === 1 && names[0] === keep;
    }, x2.outName, { timeout: 10000 });
    assert.ok(Math.abs(probe(out2).duration - want.duration) <= 1 / 30 + 0.01);
    assert.deepEqual(errors, []);
    await context.close();
  });

  test('cancelling an export deletes its partial file, and the next export works', async () => {
    const { context, page, errors } = await ready({ frames: 450, container: 'webm' });
    await page.click('#export-button');
    await waitState(page, 'exporting', 10000);
    await page.waitForFunction(() => Number(document.querySelector('#progress').value) > 30, null, { timeout: 60000 });
    const during = await exportFiles(page);
    assert.equal(during.length, 1, `one file being written: ${during}`);
    await page.click('#cancel-button');
    await waitMessage(page, /Export cancelled/);
    assert.equal(await state(page), 'tracked');
    await page.waitForFunction(async () => {
      const d = await (await navigator.storage.getDirectory()).getDirectoryHandle('talkface-exports');
      for await (const _ of d) return false;
      return true;
    }, null, { timeout: 10000 });
    const x = await exportOnce(page, join(env.dir, 'after-cancel.webm'));
    assert.equal(x.sink, 'opfs');
    assert.equal(probe(join(env.dir, 'after-cancel.webm')).video.frames, 450);
    assert.equal(decodeErrors(join(env.dir, 'after-cancel.webm')), '');
    assert.deepEqual(errors, []);
    await context.close();
  });
});
