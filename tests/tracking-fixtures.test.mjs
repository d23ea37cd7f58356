// Tracking that holds on the fixtures' hard clips, in the page's default (guided) mode, against
// their reference landmarks (the first 300 frames): d6 (34 s of grimaces), d13 (a portrait-format
// phone video), d3 (nodding and turning). Targets: mean ≤ 2 px and p95 ≤ 5 px over the 9 named
// points; no frame whose mean error exceeds 0.25 MW0, neither tracked nor as composed (the
// engine's safe plan, web/src/points/compose-plan.ts); at most 2 % of the frames held. Skipped
// without ../shared/fixtures. The synthetic expressive clip (exact truth) is wasm/tests/tracking_expressive.rs.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { usePage } from './helpers/browser.mjs';
import { FIXTURES, clipReference, fixtureClip, trackBench } from '../scripts/bench-track.mjs';
import { composedTracks } from '../scripts/engine-node.mjs';
import { trackingError } from '../eval/metrics.mjs';

const haveFixtures = existsSync(`${FIXTURES}/video-models/d6.mp4`);
const env = usePage('talkface-trackfix-', { skip: !haveFixtures });
const FRAMES = 300;

/** MW0 of the reference's frame 0: the distance between the mouth corners 8.4 and 8.3. */
function mw0(ref) {
  const [l, r] = ['8.4', '8.3'].map((n) => ref.frames[0][ref.names.indexOf(n)]);
  return Math.hypot(r[0] - l[0], r[1] - l[1]);
}

for (const clip of ['d6', 'd13', 'd3']) {
  test(`${clip}: guided tracking holds (mean ≤ 2 px, p95 ≤ 5 px, no frame over 0.25 MW0, ≤ 2 % held)`, { skip: haveFixtures ? false : 'no ../shared/fixtures', timeout: 600000 }, async () => {
    const r = await trackBench(env.browser, env.server, {
      clips: [fixtureClip(clip, env.dir)], modes: ['guided'], frames: FRAMES, photo: `${FIXTURES}/photos/woman-frontal.jpg`, keepTracks: true,
    });
    assert.deepEqual(r.errors, []);
    const run = r.runs[0];
    assert.equal(run.mode, 'guided', run.failed ?? run.message);
    const ref = clipReference(clip, FRAMES);
    const limit = 0.25 * mw0(ref);
    const plan = await composedTracks(run.tracks);
    assert.ok(plan, 'the engine is built and the tracks carry a confidence');
    const composed = trackingError({ ...run.tracks, frames: plan.frames }, ref);
    const held = plan.held.reduce((a, h) => a + (h ? 1 : 0), 0) / plan.held.length;
    console.log(`${clip}: ${run.frames} frames in ${run.seconds.toFixed(1)} s (${run.fps.toFixed(1)} frames/s); mean ${run.mean.toFixed(2)} px, p95 ${run.p95.toFixed(2)}, worst frame ${run.worstFrame.meanPx.toFixed(2)} px (limit ${limit.toFixed(1)}); composed worst frame ${composed.worstFrame.meanPx.toFixed(2)} px; held ${(100 * held).toFixed(1)} %; found ${run.found}`);
    assert.ok(run.found >= 0.98 * run.frames, `the face found on ${run.found} of ${run.frames} frames`);
    assert.ok(run.mean <= 2, `mean ${run.mean} px`);
    assert.ok(run.p95 <= 5, `p95 ${run.p95} px`);
    assert.ok(run.worstFrame.meanPx <= limit, `frame ${run.worstFrame.frame}: ${run.worstFrame.meanPx} px`);
    assert.ok(composed.worstFrame.meanPx <= limit, `composed frame ${composed.worstFrame.frame}: ${composed.worstFrame.meanPx} px`);
    assert.ok(held <= 0.02, `${(100 * held).toFixed(1)} % of the frames held`);
  });
}
