// The browser tests' view of scripts/lib/browser.mjs: Chromium, ports and servers.
import { launch as launchWith } from '../../scripts/lib/browser.mjs';

export { ROOT, chromePath, startPreview } from '../../scripts/lib/browser.mjs';

/** Launches Chromium with the shared flags and `extraArgs`. */
export function launch(extraArgs = []) {
  return launchWith({ args: extraArgs });
}
