// Driving the talkface page like a person: files, boxes, drags, buttons, downloads.
import { readFile } from 'node:fs/promises';

export async function state(page) {
  return page.evaluate(() => document.body.dataset.state);
}

export async function message(page) {
  return page.evaluate(() => {
    const m = document.querySelector('#message');
    return { level: m.dataset.level, text: m.textContent };
  });
}

/** Waits until #message matches `re` (returns the message). */
export async function waitMessage(page, re, timeout = 30000) {
  await page.waitForFunction((src) => new RegExp(src).test(document.querySelector('#message').textContent), re.source, { timeout });
  return message(page);
}

export async function waitState(page, s, timeout = 120000) {
  await page.waitForFunction((want) => document.body.dataset.state === want, s, { timeout });
}

/** Image pixel → page coordinates on an editor canvas shown at zoom 1 (image fitted and centred). */
export async function imageToPage(page, selector, iw, ih, x, y) {
  const b = await page.locator(selector).boundingBox();
  const k = Math.min(b.width / iw, b.height / ih);
  return { x: b.x + (b.width - iw * k) / 2 + x * k, y: b.y + (b.height - ih * k) / 2 + y * k };
}

/** Presses a box button and drags a box (image pixels) on the canvas with the mouse. */
export async function drawBox(page, button, selector, iw, ih, box) {
  await page.click(button);
  const a = await imageToPage(page, selector, iw, ih, box.x0, box.y0);
  const b = await imageToPage(page, selector, iw, ih, box.x1, box.y1);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move((a.x + b.x) / 2, (a.y + b.y) / 2, { steps: 4 });
  await page.mouse.move(b.x, b.y, { steps: 4 });
  await page.mouse.up();
}

/** Clicks a button and returns the download (saved to `path`) and its parsed JSON when asked. */
export async function download(page, button, path, { timeout = 240000 } = {}) {
  const [d] = await Promise.all([page.waitForEvent('download', { timeout }), page.click(button)]);
  await d.saveAs(path);
  return { name: d.suggestedFilename(), path };
}

export async function downloadJson(page, button, path) {
  const d = await download(page, button, path, { timeout: 30000 });
  return { ...d, json: JSON.parse(await readFile(path, 'utf8')) };
}

/** A .face.json document from named points. */
export function faceFile(width, height, points) {
  return JSON.stringify({ format: 'talkface.face/1', width, height, points });
}
