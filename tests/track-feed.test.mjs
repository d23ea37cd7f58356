// The export worker reads the page's tracks chunk by chunk (web/src/export/track-feed.ts): every frame's
// points and head come out as the page holds them, in order across chunk boundaries, after jumps,
// and past the page's last frame (empty, no hang). Runs in Node (MessageChannel), no browser.
import assert from 'node:assert/strict';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { after, before, test } from 'node:test';
import { build } from 'vite';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..');
let dir;
let feedModule;

before(async () => {
  dir = mkdtempSync(join(tmpdir(), 'talkface-feed-'));
  await build({
    configFile: false, logLevel: 'warn', publicDir: false,
    build: { lib: { entry: join(root, 'web/src/export/track-feed.ts'), formats: ['es'], fileName: 'track-feed' }, outDir: dir, emptyOutDir: true, minify: false },
  });
  feedModule = await import(pathToFileURL(join(dir, 'track-feed.js')).href);
});
after(() => dir && rmSync(dir, { recursive: true, force: true }));

/** Tracks whose every number says which frame and slot it is. */
function tracks(frames) {
  const points = new Float32Array(frames * 52).map((_, i) => Math.floor(i / 52) * 100 + (i % 52));
  const head = new Float32Array(frames * 4).map((_, i) => -(Math.floor(i / 4) * 10 + (i % 4)));
  return { points, head };
}

/** `p`, or a failure after `ms` (a timer keeps Node alive, so a hang fails instead of ending the run). */
function within(p, ms = 5000) {
  let timer;
  return Promise.race([p, new Promise((_, reject) => { timer = setTimeout(() => reject(new Error(`no answer in ${ms} ms`)), ms); })])
    .finally(() => clearTimeout(timer));
}

async function read(feed, index) {
  const wait = feed.ready(index);
  if (wait) await within(wait);
  return { points: Array.from(feed.points(index)), head: feed.head(index) && Array.from(feed.head(index)) };
}

const expected = (i) => ({
  points: Array.from({ length: 52 }, (_, j) => i * 100 + j),
  head: Array.from({ length: 4 }, (_, k) => -(i * 10 + k)),
});

function open(frames, chunk, pageFrames = frames) {
  const { TrackFeed, serveTracks } = feedModule;
  const t = tracks(pageFrames);
  const served = serveTracks(t.points, t.head);
  // The export may run over more frames than the page has tracks for.
  const feed = new TrackFeed({ ...served.tracks, frames }, chunk);
  const stop = served.stop;
  return { feed, done: () => { feed.close(); stop(); } };
}

test('in order: every frame across many chunk boundaries, waiting only where a chunk is late', async () => {
  const { feed, done } = open(1000, 64);
  let waits = 0;
  for (let i = 0; i < 1000; i++) {
    const w = feed.ready(i);
    if (w) { waits++; await within(w); }
    assert.deepEqual({ points: Array.from(feed.points(i)), head: Array.from(feed.head(i)) }, expected(i), `frame ${i}`);
    // The consumer's work between frames: the page refills the other chunk meanwhile.
    if (i % 8 === 0) await new Promise((r) => setImmediate(r));
  }
  done();
  // With the next chunk asked for as soon as one is entered, reads rarely wait (the first does).
  assert.ok(waits >= 1 && waits <= 16, `waits ${waits}`);
});

test('jumps back and forth, and a chunk smaller than the track', async () => {
  const { feed, done } = open(300, 50);
  for (const i of [0, 299, 5, 150, 149, 151, 42, 250, 0, 298]) assert.deepEqual(await read(feed, i), expected(i), `frame ${i}`);
  done();
});

test('frames the page has no tracks for give empty points, not a hang', async () => {
  const { feed, done } = open(120, 32, 100);
  assert.deepEqual(await read(feed, 99), expected(99));
  const past = await read(feed, 110);
  assert.equal(past.points.length, 0);
  assert.equal((await read(feed, 500)).points.length, 0, 'beyond the export: empty at once');
  done();
});

test('without head data the head is undefined', async () => {
  const { TrackFeed, serveTracks } = feedModule;
  const t = tracks(10);
  const { tracks: channel, stop } = serveTracks(t.points, undefined);
  assert.equal(channel.withHead, false);
  assert.equal(channel.frames, 10);
  const feed = new TrackFeed(channel);
  const r = await read(feed, 7);
  assert.deepEqual(r.points, expected(7).points);
  assert.equal(r.head, undefined);
  feed.close();
  stop();
});

test('close while a chunk is at the page: the waiting read resolves with no points, later reads too', async () => {
  const { TrackFeed, serveTracks } = feedModule;
  const t = tracks(2000);
  const served = serveTracks(t.points, t.head);
  // The close comes before the page's answers can arrive (they are messages, delivered later).
  const feed = new TrackFeed(served.tracks, 64);
  const wait = feed.ready(1500); // a jump: both chunks are away, so this one waits
  assert.ok(wait, 'frame 1500 is not in hand at once');
  feed.close();
  await within(wait);
  assert.equal(feed.points(1500).length, 0);
  assert.equal(feed.ready(3), null, 'after close: no wait');
  assert.equal(feed.points(3).length, 0);
  assert.equal(feed.head(3), undefined);
  served.stop();
});
