// The page loads the SIMD build of the engine where the browser validates wasm SIMD (Chromium
// does), and the plain build where it does not (simulated: the workers' WebAssembly.validate
// answers false), and works with either: the built-in example gets tracked.
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';

import { chromePath, ROOT, usePage } from './helpers/browser.mjs';

const missing = !chromePath() ? 'no Chromium (apt-get install chromium)' : null;
const haveExample = existsSync(join(ROOT, 'public', 'example', 'model.webm'));

describe('engine build chosen at run time', { skip: missing || false }, () => {
  const env = usePage('talkface-simd-');

  /** Opens the page; `noSimd` makes WebAssembly.validate false in the page's workers. Returns the engine .wasm files asked for. */
  async function open(noSimd) {
    const context = await env.browser.newContext();
    const wasm = [];
    context.on('request', (r) => {
      const m = /\/(talkface(?:_simd)?_bg)-[^/]*\.wasm$/.exec(r.url());
      if (m) wasm.push(m[1]);
    });
    if (noSimd) {
      await context.route(/\/assets\/[^/]*worker[^/]*\.js$/, async (route) => {
        const r = await route.fetch();
        await route.fulfill({ response: r, body: `WebAssembly.validate = () => false;\n${await r.text()}` });
      });
    }
    const page = await context.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e.message || e)));
    await page.goto(env.server.url);
    if (haveExample) {
      await page.waitForFunction(() => document.body.dataset.state === 'tracked', null, { timeout: 120000 });
    } else {
      await page.waitForFunction(() => !/^\s*loading\b/i.test(document.querySelector('#message').textContent || ''), null, { timeout: 60000 });
    }
    for (const t0 = Date.now(); wasm.length === 0 && Date.now() - t0 < 10000; ) await new Promise((r) => setTimeout(r, 100));
    const level = await page.evaluate(() => document.querySelector('#message').dataset.level);
    await context.close();
    return { wasm, errors, level };
  }

  test('SIMD where it validates', async () => {
    const r = await open(false);
    assert.ok(r.wasm.length > 0, 'the engine was loaded');
    assert.deepEqual([...new Set(r.wasm)], ['talkface_simd_bg']);
    assert.deepEqual(r.errors, []);
    assert.notEqual(r.level, 'error');
  });

  test('the plain build where SIMD does not validate', async () => {
    const r = await open(true);
    assert.ok(r.wasm.length > 0, 'the engine was loaded');
    assert.deepEqual([...new Set(r.wasm)], ['talkface_bg']);
    assert.deepEqual(r.errors, []);
    assert.notEqual(r.level, 'error');
  });
});
