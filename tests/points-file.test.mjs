// Points files on the page: a crossed file (mouth corners swapped, lips upside down) is refused
// when it is loaded, naming the pair that is crossed; the same file uncrossed loads.
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { chromePath, ROOT, usePage } from './helpers/browser.mjs';
import { message, waitMessage } from './helpers/page.mjs';

const EXAMPLE = join(ROOT, 'public', 'example');
const missing = !chromePath() ? 'no Chromium (apt-get install chromium)' : null;

/** The example photo's points with `a` and `b` swapped (each pair in turn). */
function crossed(points, ...pairs) {
  const p = { ...points };
  for (const [a, b] of pairs) [p[a], p[b]] = [p[b], p[a]];
  return p;
}

const env = usePage('talkface-points-', { skip: Boolean(missing) });

test('a crossed points file is refused at load, naming the crossed pair', { skip: missing ?? false }, async () => {
  const doc = JSON.parse(readFileSync(join(EXAMPLE, 'photo.face.json'), 'utf8'));
  const file = (name, points) => {
    const path = join(env.dir, name);
    writeFileSync(path, JSON.stringify({ ...doc, points }));
    return path;
  };
  const cases = [
    ['corners.face.json', crossed(doc.points, ['8.4', '8.3']), /crossed: 8\.4 \(left mouth corner\) is right of 8\.3 \(right mouth corner\)/],
    ['lips.face.json', crossed(doc.points, ['8.1', '8.2']), /crossed: 8\.1 \(top of the upper lip\) is below 8\.2 \(bottom of the lower lip\)/],
    ['both.face.json', crossed(doc.points, ['8.4', '8.3'], ['8.1', '8.2']), /crossed: 8\.4 \(left mouth corner\) is right of 8\.3/],
  ];
  const page = await env.browser.newPage();
  await page.route(/\/example\//, (route) => route.abort());
  await page.goto(env.server.url);
  await waitMessage(page, /Drop a photo/, 60000);
  await page.setInputFiles('#photo-input', join(EXAMPLE, 'photo.png'));
  await waitMessage(page, /Photo .* loaded/);
  for (const [name, points, re] of cases) {
    await page.setInputFiles('#photo-points-input', file(name, points));
    const m = await waitMessage(page, new RegExp(name.replace('.', '\\.')));
    assert.equal(m.level, 'error', `${name}: ${m.text}`);
    assert.match(m.text, re);
  }
  await page.setInputFiles('#photo-points-input', file('fine.face.json', doc.points));
  const ok = await waitMessage(page, /Loaded photo points from fine\.face\.json/);
  assert.equal(ok.level, 'info');
  assert.equal((await message(page)).level, 'info');
  await page.close();
});
