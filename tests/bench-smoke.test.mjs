// Smoke run of the bench (`npm run bench -- --smoke`): a tiny synthetic clip, one round, tiny
// memory models, no native benches. Checks that it runs and that the table has every row with
// finite numbers; no timing is asserted (timings belong to the bench itself).
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { chromePath, ROOT } from './helpers/browser.mjs';
import { haveFfmpeg } from './helpers/media.mjs';

const missing = !chromePath() ? 'no Chromium (apt-get install chromium)' : !haveFfmpeg() ? 'no ffmpeg (apt-get install ffmpeg)' : null;

/** Every row of the table, with the columns that must hold a number. */
const ROWS = {
  'ncc-thesis': ['talkface', 'peer', 'ratio'],
  'ncc-robust': ['talkface', 'peer', 'ratio'],
  track: ['talkface'],
  compose: ['talkface', 'peer', 'ratio'],
  'remap-full': ['peer'],
  export: ['talkface', 'peer', 'ratio'],
  'memory-short': ['talkface', 'peer'],
  'memory-long': ['talkface', 'peer', 'ratio'],
  'wasm-size': ['talkface', 'simd'],
  // Tracking in the page: guided has numbers only where the detector finds a face in the clip.
  'track-guided': [],
  detector: [],
  'track-robust': ['talkface', 'peer', 'ratio'],
  'first-detection': ['talkface'],
};

test('npm run bench -- --smoke gives the whole table', { skip: missing || false, timeout: 180000 }, () => {
  const t0 = Date.now();
  const r = spawnSync('bash', ['scripts/bench.sh', '--smoke'], { cwd: ROOT, encoding: 'utf8', timeout: 170000 });
  assert.equal(r.status, 0, `bench --smoke failed:\n${(r.stderr || '').slice(-3000)}`);
  console.log(`bench --smoke: ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  // ONE markdown table on stdout, also written as markdown and JSON.
  const tables = r.stdout.split('\n').filter((l) => l.startsWith('| measure |'));
  assert.equal(tables.length, 1, 'one table on stdout');
  const json = join(ROOT, '.cache', 'bench', 'smoke.json');
  const md = join(ROOT, '.cache', 'bench', 'smoke.md');
  assert.ok(existsSync(json) && existsSync(md), 'smoke.json and smoke.md written');
  assert.ok(readFileSync(md, 'utf8').includes('| measure |'));
  const { meta, rows } = JSON.parse(readFileSync(json, 'utf8'));
  assert.equal(meta.smoke, true);
  const byId = Object.fromEntries(rows.map((x) => [x.id, x]));
  // Where the browser runs wasm SIMD (Chromium does), the export is also timed with that build.
  const want = { ...ROWS, ...(Number.isFinite(byId['wasm-size']?.simd) && Number.isFinite(byId['ncc-thesis']?.simd) ? { 'export-simd': ['talkface', 'peer', 'ratio'] } : {}) };
  assert.deepEqual(Object.keys(byId).sort(), Object.keys(want).sort(), 'every row, and no other');
  for (const [id, cols] of Object.entries(want)) {
    for (const c of cols) assert.ok(Number.isFinite(byId[id][c]), `${id}.${c} = ${byId[id][c]} is a finite number`);
    // Optional columns, when present, are numbers too (e.g. the SIMD build where it runs).
    for (const c of ['talkface', 'simd', 'peer', 'ratio']) {
      if (byId[id][c] !== undefined && byId[id][c] !== null) assert.ok(Number.isFinite(byId[id][c]), `${id}.${c} = ${byId[id][c]}`);
    }
    assert.ok(r.stdout.includes(byId[id].label.slice(0, 30)), `${id} is in the printed table`);
  }
  // Times, sizes and memory are positive; the ratios are what they claim to be.
  for (const id of ['ncc-thesis', 'ncc-robust', 'track', 'compose', 'export', 'memory-short', 'wasm-size']) assert.ok(byId[id].talkface > 0, id);
  const used = (x) => (Number.isFinite(x.simd) ? x.simd : x.talkface); // the build the page picks
  assert.ok(Math.abs(byId['ncc-thesis'].ratio - byId['ncc-thesis'].peer / used(byId['ncc-thesis'])) < 1e-9);
  assert.ok(Math.abs(byId.export.ratio - byId.export.talkface / byId.export.peer) < 1e-9);
  assert.ok(Math.abs(byId['memory-long'].ratio - byId['memory-long'].talkface / byId['memory-short'].talkface) < 1e-9);
});
