// Review and fix on the page: the built-in example is tracked, a point dragged on a later frame
// makes that frame a key frame (only the frames around it track again, and the key's points are
// the tracks' there), undo takes the key back out; the tracks JSON is `talkface.tracks/1` with its
// key frames, loads back in place of tracking, and one for another clip is refused, nothing lost.
import assert from 'node:assert/strict';
import { existsSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { chromePath, ROOT, usePage } from './helpers/browser.mjs';
import { downloadJson, imageToPage, message, waitMessage, waitState } from './helpers/page.mjs';

const missing = !chromePath()
  ? 'no Chromium (apt-get install chromium)'
  : !existsSync(join(ROOT, 'dist', 'example', 'model.webm'))
    ? 'no built-in example in dist/ (npm run build)'
    : null;
const env = usePage('talkface-review-', { skip: Boolean(missing) });

/** Opens the page on the built-in example and waits for its tracks. */
async function exampleTracked() {
  const page = await env.browser.newPage({ viewport: { width: 1440, height: 900 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(env.server.url);
  await waitState(page, 'tracked', 120000);
  return { page, errors };
}

async function showFrame(page, i) {
  await page.evaluate((v) => {
    const s = document.querySelector('#frame-slider');
    s.value = String(v);
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, i);
  await page.waitForFunction((v) => document.querySelector('#frame-label').textContent.startsWith(`${v + 1} /`), i);
}

/** Drags point `name` of frame `i` (as the tracks file `t` has it) by (dx, dy) image pixels on the frame editor. */
async function dragPoint(page, t, i, name, dx, dy) {
  const [x, y] = t.frames[i][t.points.indexOf(name)];
  const a = await imageToPage(page, '#frame-canvas', t.width, t.height, x, y);
  const b = await imageToPage(page, '#frame-canvas', t.width, t.height, x + dx, y + dy);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move((a.x + b.x) / 2, (a.y + b.y) / 2, { steps: 3 });
  await page.mouse.move(b.x, b.y, { steps: 3 });
  await page.mouse.up();
}

const near = (p, q, eps = 0.02) => Math.abs(p[0] - q[0]) <= eps && Math.abs(p[1] - q[1]) <= eps;

test('a point dragged on a later frame makes a key frame, undo takes it out; the tracks JSON has format and keys', { skip: missing ?? false }, async () => {
  const { page, errors } = await exampleTracked();
  const file = (name) => join(env.dir, name);
  const t0 = (await downloadJson(page, '#tracks-button', file('t0.json'))).json;
  assert.equal(t0.format, 'talkface.tracks/1');
  assert.equal(t0.frameCount, t0.frames.length);
  assert.deepEqual(t0.keyframes.map((k) => k.frame), [t0.referenceFrame]);
  assert.deepEqual(t0.keyframes[0].points, t0.frames[t0.referenceFrame]);

  const K = 60;
  const k2 = t0.points.indexOf('8.2');
  await showFrame(page, K);
  await dragPoint(page, t0, K, '8.2', 0, 8);
  const m = await waitMessage(page, /Key frame 61 set: frames \d+–\d+ tracked again/, 120000);
  assert.equal(m.level, 'info', m.text);
  console.log(m.text);
  await waitState(page, 'tracked');
  const [, a, b] = /frames (\d+)–(\d+)/.exec(m.text).map(Number);
  assert.equal(a, t0.referenceFrame + 1, 'from the key before (the reference frame)');
  assert.equal(b, t0.frameCount, 'to the end: no key after it');
  const t1 = (await downloadJson(page, '#tracks-button', file('t1.json'))).json;
  assert.deepEqual(t1.keyframes.map((k) => k.frame), [t0.referenceFrame, K]);
  const moved = t1.keyframes[1].points[k2];
  assert.ok(moved[1] > t0.frames[K][k2][1] + 4, `8.2 dragged down: ${t0.frames[K][k2]} → ${moved}`);
  assert.deepEqual(t1.frames[K], t1.keyframes[1].points, "the key's points are the tracks' on its frame");
  assert.equal(await page.locator('#delete-key-button').isDisabled(), false, 'Delete key enabled on a key');
  console.log(`key frame ${K + 1}: 8.2 ${t0.frames[K][k2]} → ${moved}`);

  await page.click('#frame-undo');
  await waitMessage(page, /Undone: frames/, 120000);
  await waitState(page, 'tracked');
  const t2 = (await downloadJson(page, '#tracks-button', file('t2.json'))).json;
  assert.deepEqual(t2.keyframes.map((k) => k.frame), [t0.referenceFrame]);
  assert.ok(near(t2.frames[K][k2], t0.frames[K][k2], 0.05), `undo: 8.2 back at ${t0.frames[K][k2]}, is ${t2.frames[K][k2]}`);
  assert.equal(await page.locator('#delete-key-button').isDisabled(), true);

  // Redo brings the key back; Delete on it deletes it.
  await page.click('#frame-redo');
  await waitMessage(page, /Redone: frames/, 120000);
  await waitState(page, 'tracked');
  await page.click('#frame-canvas', { position: { x: 2, y: 2 } });
  await page.keyboard.press('Delete');
  await waitMessage(page, /Key frame 61 deleted/, 120000);
  await waitState(page, 'tracked');
  const t3 = (await downloadJson(page, '#tracks-button', file('t3.json'))).json;
  assert.deepEqual(t3.keyframes.map((k) => k.frame), [t0.referenceFrame]);
  assert.deepEqual(errors, []);
  await page.close();
});

test('a tracks JSON loads in place of tracking; one for another clip or of another format is refused, nothing lost', { skip: missing ?? false }, async () => {
  const { page, errors } = await exampleTracked();
  const file = (name) => join(env.dir, name);
  const t0 = (await downloadJson(page, '#tracks-button', file('mine.tracks.json'))).json;
  const write = (name, doc) => {
    writeFileSync(file(name), JSON.stringify(doc));
    return file(name);
  };
  const refusals = [
    ['short.tracks.json', { ...t0, frames: t0.frames.slice(1), frameCount: t0.frameCount - 1 }, /for another clip: 480×480 with 132 frames, but this video model is 480×480 with 133 frames/],
    ['wide.tracks.json', { ...t0, width: 512 }, /for another clip: 512×480 with 133 frames/],
    ['old.tracks.json', { ...t0, format: undefined }, /not a talkface tracks file \(its "format" is null, expected "talkface\.tracks\/1"\)/],
  ];
  for (const [name, doc, re] of refusals) {
    await page.setInputFiles('#tracks-input', write(name, doc));
    const m = await waitMessage(page, new RegExp(name.replace(/\./g, '\\.')));
    assert.equal(m.level, 'error', m.text);
    assert.match(m.text, re);
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'tracked', 'the tracks are kept');
  }
  const kept = (await downloadJson(page, '#tracks-button', file('kept.json'))).json;
  assert.deepEqual(kept.frames, t0.frames, 'a refused file changes nothing');

  // A reviewed file: a key on frame 90 whose points are off by 3 px; it loads, nothing tracks.
  const K = 90;
  const keyPts = t0.frames[K].map(([x, y]) => [x + 3, y]);
  const frames = t0.frames.slice();
  frames[K] = keyPts;
  // Confidence low on frames 21–23 and 101–105.
  const confidence = t0.frames.map((_, i) => ((i >= 20 && i <= 22) || (i >= 100 && i <= 104) ? 0.2 : 0.9));
  const reviewed = { ...t0, frames, confidence, keyframes: [...t0.keyframes, { frame: K, points: keyPts }] };
  // Dropped on the page (a JSON is told from a points file by its content).
  const buffer = readFileSync(write('reviewed.tracks.json', reviewed)).toString('base64');
  const dt = await page.evaluateHandle((b64) => {
    const d = new DataTransfer();
    d.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], 'reviewed.tracks.json', { type: 'application/json' }));
    return d;
  }, buffer);
  await page.dispatchEvent('#frame-panel', 'drop', { dataTransfer: dt });
  const m = await waitMessage(page, /Loaded the tracks of 133 frames from reviewed\.tracks\.json/);
  assert.match(m.text, /2 key frames/);
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'tracked');
  const back = (await downloadJson(page, '#tracks-button', file('back.json'))).json;
  assert.deepEqual(back.frames[K], keyPts);
  assert.deepEqual(back.keyframes.map((k) => k.frame), [t0.referenceFrame, K]);
  await showFrame(page, K);
  assert.equal(await page.locator('#delete-key-button').isDisabled(), false);
  assert.match(m.text, /2 doubtful stretches/);

  // n / Shift+N jump between the doubtful frames.
  const label = () => page.textContent('#frame-label');
  await page.keyboard.press('n');
  await page.waitForFunction(() => document.querySelector('#frame-label').textContent.startsWith('101 /'));
  await page.keyboard.press('n');
  await page.waitForFunction(() => document.querySelector('#frame-label').textContent.startsWith('21 /'));
  await page.keyboard.press('Shift+N');
  await page.waitForFunction(() => document.querySelector('#frame-label').textContent.startsWith('101 /'));
  assert.match(await label(), /^101 \//);

  // The key's marker dragged from frame 91 to 96 on the timeline: the key moves with its points.
  const box = await page.locator('#chart').boundingBox();
  const at = (i) => ({ x: box.x + 8 + (i / 132) * (box.width - 16), y: box.y + box.height - 6 });
  const from = at(K);
  const to = at(K + 5);
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(to.x, to.y, { steps: 4 });
  await page.mouse.up();
  await waitMessage(page, /Key frame 91 moved to frame 96: frames \d+–\d+ tracked again/, 120000);
  await waitState(page, 'tracked');
  const movedKey = (await downloadJson(page, '#tracks-button', file('moved.json'))).json;
  assert.deepEqual(movedKey.keyframes.map((k) => k.frame), [t0.referenceFrame, K + 5]);
  assert.deepEqual(movedKey.keyframes[1].points, keyPts);
  assert.deepEqual(movedKey.frames[K + 5], keyPts);
  assert.equal(movedKey.confidence[K + 5], 1, 'a key is sure');
  assert.deepEqual(errors, []);
  await page.close();
});
