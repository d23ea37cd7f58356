// Launches Debian's Chromium through playwright-core (never a downloaded browser).
import { existsSync } from 'node:fs';
import { chromium } from 'playwright-core';

export const CHROME_FLAGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--autoplay-policy=no-user-gesture-required',
];

export function chromePath() {
  for (const p of [process.env.CHROME, '/usr/bin/chromium', '/usr/bin/chromium-browser', '/usr/bin/google-chrome']) {
    if (p && existsSync(p)) return p;
  }
  return null;
}

export async function launch(extraArgs = []) {
  const executablePath = chromePath();
  if (!executablePath) throw new Error('no Chromium found (apt-get install chromium)');
  return chromium.launch({ executablePath, args: [...CHROME_FLAGS, ...extraArgs] });
}

/** Records every request that leaves the page's origin (data:/blob: are local). */
export function watchRequests(page, origin) {
  const outside = [];
  page.on('request', (req) => {
    const u = req.url();
    if (u.startsWith('data:') || u.startsWith('blob:')) return;
    if (!u.startsWith(origin)) outside.push(u);
  });
  return outside;
}
