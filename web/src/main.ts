/**
 * talkface page: the thesis's workflow (§5.1) in the browser. Photo and video
 * model in, 26 points on each (box → template, drag, symmetry), tracking in a
 * worker, a timeline with MW0/MH0/state (Fig. 3.5), playback side by side, and
 * a WebM download. The engine runs only in workers (workers/). This file only
 * starts the page; web/README.md maps the folders and the selector contract.
 */
import './style.css';
import { errText } from './app/dom';
import { makeEditors } from './app/editors';
import { markEngineReady, startExample } from './app/example';
import { wireInputs } from './app/inputs';
import { clearMessage, say } from './app/messages';
import { setState } from './app/store';
import { update } from './app/view';
import { sweepExportFiles } from './export/export-store';
import { liveExports } from './export/run';
import { setLowConfidence } from './points/confidence';
import { timeline } from './app/playback';
import { pointsBridge } from './workers/spawn';

async function main(): Promise<void> {
  wireInputs();
  // Export files a closed tab left behind (one still being written is locked and stays).
  void sweepExportFiles(10 * 60_000, liveExports);
  update();
  say('info', 'Loading the engine…');
  let model;
  try {
    ({ model } = await pointsBridge.call('model'));
    const low = await pointsBridge.call('lowConfidence');
    setLowConfidence(low);
    timeline.low = low;
  } catch (e) {
    say('error', `The engine failed to load: ${errText(e)}`);
    return;
  }
  setState({ model });
  makeEditors(model);
  markEngineReady();
  update();
  clearMessage();
  await startExample();
}

void main();
