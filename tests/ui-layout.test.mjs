// The page's layout in headless Chromium, on the built-in example once it is tracked: at 1440×900
// and at 390×844 nothing sticks out sideways (no horizontal scroll), at 1440×900 Track and Download
// are in the window without scrolling, and at 390×844 every undo / redo button is inside the
// window's width. Screenshots of both go to the temp folder, to look at. Also two consistencies:
// a new video model is shown fitted (not with the last one's zoom), and "Tracking cancelled." goes
// when tracking starts again.
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, test } from 'node:test';

import { chromePath, ROOT, usePage } from './helpers/browser.mjs';
import { message, waitMessage, waitState } from './helpers/page.mjs';

const EXAMPLE = join(ROOT, 'dist', 'example', 'model.webm');
const skip = !chromePath()
  ? 'no Chromium (apt-get install chromium)'
  : !existsSync(EXAMPLE)
    ? 'no built-in example in dist/ (public/example/)'
    : false;


const env = usePage('talkface-layout-', { skip: Boolean(skip) });

/** The page at `width` × `height` with the example loaded and tracked. */
async function openTracked(width, height) {
  const context = await env.browser.newContext({ viewport: { width, height } });
  const page = await context.newPage();
  await page.goto(env.server.url);
  await waitState(page, 'tracked', 120000);
  return { context, page };
}

/** Where an element is, in window pixels (not scrolled). */
function rect(page, selector) {
  return page.evaluate((sel) => {
    const r = document.querySelector(sel).getBoundingClientRect();
    return { left: r.left, top: r.top, right: r.right, bottom: r.bottom, width: r.width, height: r.height };
  }, selector);
}

async function overflow(page) {
  return page.evaluate(() => ({ scrollWidth: document.documentElement.scrollWidth, innerWidth, innerHeight }));
}

describe('layout', { skip }, () => {

  test('1440×900: no sideways scroll; Track and Download are in the window', async () => {
    const { context, page } = await openTracked(1440, 900);
    try {
      await page.screenshot({ path: join(tmpdir(), 'talkface-layout-1440x900.png') });
      const o = await overflow(page);
      assert.ok(o.scrollWidth <= o.innerWidth, `page is ${o.scrollWidth} px wide in a ${o.innerWidth} px window`);
      for (const sel of ['#track-button', '#export-button', '#result-canvas']) {
        const r = await rect(page, sel);
        assert.ok(r.width > 0 && r.height > 0, `${sel} is not shown`);
        assert.ok(r.left >= 0 && r.right <= o.innerWidth, `${sel} spans x ${r.left}–${r.right} of ${o.innerWidth}`);
        if (sel !== '#result-canvas') {
          assert.ok(r.top >= 0 && r.bottom <= o.innerHeight, `${sel} spans y ${r.top}–${r.bottom} of ${o.innerHeight}`);
        }
      }
    } finally {
      await context.close();
    }
  });

  test('390×844: no sideways scroll; undo and redo are inside the width', async () => {
    const { context, page } = await openTracked(390, 844);
    try {
      await page.screenshot({ path: join(tmpdir(), 'talkface-layout-390x844.png'), fullPage: true });
      const o = await overflow(page);
      assert.ok(o.scrollWidth <= o.innerWidth, `page is ${o.scrollWidth} px wide in a ${o.innerWidth} px window`);
      for (const sel of ['#photo-undo', '#photo-redo', '#frame-undo', '#frame-redo', '#track-button', '#export-button']) {
        await page.locator(sel).scrollIntoViewIfNeeded();
        const r = await rect(page, sel);
        assert.ok(r.width > 0 && r.left >= 0 && r.right <= o.innerWidth, `${sel} spans x ${r.left}–${r.right} of ${o.innerWidth}`);
        assert.ok(r.top >= 0 && r.bottom <= o.innerHeight, `${sel} is not in the window once scrolled to`);
      }
    } finally {
      await context.close();
    }
  });

  test('a new video model is shown fitted, not with the last one zoomed in', async () => {
    const { context, page } = await openTracked(1280, 860);
    try {
      await page.click('#frame-zoom-in');
      await page.click('#frame-zoom-in');
      const zoomed = Number(await page.getAttribute('#frame-canvas', 'data-zoom'));
      assert.ok(zoomed > 2, `zoom after two clicks: ${zoomed}`);
      // The same size as the last one (the example's model again): its view must not be kept.
      await page.setInputFiles('#video-input', join(ROOT, 'public', 'example', 'model.webm'));
      await page.waitForFunction(() => document.querySelector('#video-name').textContent === 'model.webm', null, {
        timeout: 30000,
      });
      await page.waitForFunction(() => window.talkfaceDebug?.frameCount > 0, null, { timeout: 30000 });
      assert.equal(await page.getAttribute('#frame-canvas', 'data-zoom'), '1');
    } finally {
      await context.close();
    }
  });

  test('"Tracking cancelled." goes when tracking starts again', async () => {
    const { context, page } = await openTracked(1280, 860);
    try {
      await page.selectOption('#mode-select', 'robust');
      await page.click('#track-button');
      await page.click('#cancel-button');
      await waitMessage(page, /Tracking cancelled/);
      await page.click('#track-button');
      const during = await message(page);
      assert.equal(await page.evaluate(() => document.body.dataset.state), 'tracking');
      assert.doesNotMatch(during.text, /cancelled/, 'the last run’s cancel is still shown while tracking again');
      await waitState(page, 'tracked', 60000);
      assert.match((await message(page)).text, /^Tracked \d+ frames/);
    } finally {
      await context.close();
    }
  });
});
