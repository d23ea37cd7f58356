// The browser tests' view of scripts/lib/browser.mjs: Chromium, ports and servers.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before } from 'node:test';

import { launch as launchWith, startPreview } from '../../scripts/lib/browser.mjs';

export { ROOT, chromePath, startPreview } from '../../scripts/lib/browser.mjs';

/** Launches Chromium with the shared flags and `extraArgs`. */
export function launch(extraArgs = []) {
  return launchWith({ args: extraArgs });
}

/**
 * Registers `before` / `after` hooks (in the current `describe`, or the file) that start the
 * built page's server, Chromium (with `args`) and a temp folder named `prefix…`, and stop and
 * remove them; returns the object that holds them (`server`, `browser`, `dir`) once started.
 * With `skip` set nothing is started.
 */
export function usePage(prefix, { skip = false, args = [] } = {}) {
  const env = { server: null, browser: null, dir: null };
  before(async () => {
    if (skip) return;
    env.dir = mkdtempSync(join(tmpdir(), prefix));
    env.server = await startPreview();
    env.browser = await launch(args);
  });
  after(async () => {
    await env.browser?.close();
    await env.server?.stop();
    if (env.dir) rmSync(env.dir, { recursive: true, force: true });
  });
  return env;
}
