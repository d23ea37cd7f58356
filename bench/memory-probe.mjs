// Diagnostic (not part of `npm run bench`): the JS heap of each target (page, each worker) while
// the page exports a synthetic model of bench/media.mjs (made first by a bench run, or by
// syntheticModel), with optional GC'd live sizes and heap snapshots at a point of the export, and
// (PROBE_HOOK=1) counters of the bytes the export worker reads and writes. PROBE_JSFLAGS passes
// V8 flags (e.g. --trace-gc; with DEBUG=pw:browser the browser's output shows the GCs).
// PROBE_TRACE=1 prints the export worker's heap at every sample; PROBE_DIST=dir serves another
// build of the page (A/B); the page's export rate and stages are printed at the end.
// PROBE_SAMPLING=1 (or =bytes, the sampling interval) prints the export worker's allocation
// sites of objects that survived scavenges (a sampling heap profile with
// includeObjectsCollectedByMajorGC; PROBE_SAMPLING_ALL=1: every allocation, scavenged too; the
// page's source maps are not applied: sites are in dist/, build it with --minify false).
//   node bench/memory-probe.mjs SECONDS [--gc] [--snap AT]   (AT: fraction of frames, e.g. 0.5)
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

import { launchPersistent, startPreview } from '../scripts/lib/browser.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const SECONDS = Number(process.argv[2]);
const GC = process.argv.includes('--gc');
const snapAt = process.argv.includes('--snap') ? Number(process.argv[process.argv.indexOf('--snap') + 1]) : null;
const CACHE = join(ROOT, '.cache/bench');
const model = join(CACHE, `models/synthetic-1280x720-${SECONDS}s-30fps.mp4`);
const photo = join(ROOT, '../shared/fixtures/photos/woman-frontal.jpg');
const photoPts = join(CACHE, 'woman-frontal.face.json');
const MB = 1 << 20;
const say = (s) => console.error(`[probe ${SECONDS}s] ${s}`);

const server = await startPreview(process.env.PROBE_DIST ? { outDir: process.env.PROBE_DIST } : {});
const { url } = server;

const HOOK = `(() => { const c = (self.__probe = {}); const add = (k, n) => { const e = (c[k] ||= { n: 0, bytes: 0 }); e.n++; e.bytes += n; };
const wrap = (proto, name, key, size) => { if (!proto || !proto[name]) return; const f = proto[name]; proto[name] = function (...a) { const r = f.apply(this, a);
  if (r && typeof r.then === 'function') return r.then((v) => { add(key, size(v, a, this)); return v; }); add(key, size(r, a, this)); return r; }; };
wrap(self.ReadableStreamDefaultReader && ReadableStreamDefaultReader.prototype, 'read', 'stream.read', (v) => (v && v.value ? v.value.byteLength : 0));
wrap(self.ReadableStreamBYOBReader && ReadableStreamBYOBReader.prototype, 'read', 'byob.read', (v) => (v && v.value ? v.value.byteLength : 0));
wrap(Blob.prototype, 'arrayBuffer', 'blob.arrayBuffer', (v) => v.byteLength);
wrap(self.EncodedVideoChunk && EncodedVideoChunk.prototype, 'copyTo', 'videoChunk.copyTo', (v, a, t) => t.byteLength);
wrap(self.EncodedAudioChunk && EncodedAudioChunk.prototype, 'copyTo', 'audioChunk.copyTo', (v, a, t) => t.byteLength);
wrap(self.AudioData && AudioData.prototype, 'copyTo', 'audioData.copyTo', (v, a) => a[0].byteLength);
wrap(self.FileSystemSyncAccessHandle && FileSystemSyncAccessHandle.prototype, 'write', 'opfs.write', (v, a) => a[0].byteLength);
wrap(self.WritableStreamDefaultWriter && WritableStreamDefaultWriter.prototype, 'write', 'stream.write', (v, a) => (a[0] && a[0].data ? a[0].data.byteLength : 0));
const ctor = (name, size) => { const C = self[name]; if (!C) return; self[name] = new Proxy(C, { construct(t, a, nt) { add('new ' + name, size(a[0]) || 0); return Reflect.construct(t, a, nt); } }); };
ctor('EncodedVideoChunk', (i) => i && i.data && i.data.byteLength);
ctor('EncodedAudioChunk', (i) => i && i.data && i.data.byteLength);
ctor('AudioData', (i) => i && i.data && i.data.byteLength);
ctor('VideoFrame', (i) => i && i.byteLength);
})();
`;
const profile = mkdtempSync(join(os.tmpdir(), 'probe-profile-'));
const context = await launchPersistent(profile, {
  acceptDownloads: true, viewport: { width: 1280, height: 900 },
  args: process.env.PROBE_JSFLAGS ? [`--js-flags=${process.env.PROBE_JSFLAGS}`] : [],
});
await context.route('**/*', async (route) => {
  const u = route.request().url();
  if (u.startsWith(`${url}example/`)) return route.abort();
  if (process.env.PROBE_HOOK && /\/assets\/job\.worker[^/]*\.js$/.test(u)) {
    const r = await route.fetch();
    return route.fulfill({ response: r, body: HOOK + (await r.text()) });
  }
  return route.continue();
});
const browser = context.browser();
const page = context.pages()[0] ?? await context.newPage();
await page.goto(url);
await page.waitForFunction(() => document.body.dataset.state && !/^\s*loading\b/i.test(document.getElementById('message')?.textContent || ''));
const give = async (sel, file, re) => {
  const before = await page.evaluate(() => document.getElementById('message').textContent);
  await page.setInputFiles(sel, file);
  await page.waitForFunction(([prev, src]) => {
    const m = document.getElementById('message');
    const busy = !document.getElementById('progress').hidden || document.querySelector('[data-detect="running"]');
    return m.dataset.level === 'error' || (!busy && (src ? new RegExp(src).test(m.textContent) : m.textContent !== prev));
  }, [before, re || ''], { timeout: 300000 });
};
if (await page.locator('#own-files-button').isVisible()) await page.click('#own-files-button');
await give('#photo-input', photo);
await give('#video-input', model);
await page.waitForFunction(() => window.talkfaceDebug, null, { timeout: 300000 });
await give('#photo-points-input', photoPts, 'Loaded photo points');
await give('#video-points-input', `${model}.face.json`, 'Loaded reference-frame points');
await page.selectOption('#mode-select', 'robust');
const t0 = Date.now();
await page.click('#track-button');
await page.waitForFunction(() => document.body.dataset.state === 'tracked', null, { timeout: 1800000 });
say(`tracked in ${((Date.now() - t0) / 1000).toFixed(0)} s`);
await new Promise((r) => setTimeout(r, 2000));

// CDP, non-flattened sessions, as bench/memory.mjs.
const cdp = await browser.newBrowserCDPSession();
const pending = new Map();
let nextId = 1;
const chunks = new Map();
cdp.on('Target.receivedMessageFromTarget', (e) => {
  const m = JSON.parse(e.message);
  if (m.method === 'HeapProfiler.addHeapSnapshotChunk') {
    chunks.set(e.sessionId, (chunks.get(e.sessionId) || '') + m.params.chunk);
    return;
  }
  const p = pending.get(m.id);
  if (p) { pending.delete(m.id); p(m.error ? { error: m.error } : m.result); }
});
const send = (sessionId, method, params = {}) => {
  const id = nextId++;
  const p = new Promise((r) => pending.set(id, r));
  cdp.send('Target.sendMessageToTarget', { sessionId, message: JSON.stringify({ id, method, params }) }).catch(() => pending.delete(id));
  return p;
};
const sessions = new Map();
async function attach() {
  const { targetInfos } = await cdp.send('Target.getTargets');
  for (const t of targetInfos) {
    const mine = (t.type === 'page' && t.url.startsWith(url)) || t.type === 'worker';
    if (!mine || sessions.has(t.targetId)) continue;
    try {
      const { sessionId } = await cdp.send('Target.attachToTarget', { targetId: t.targetId, flatten: false });
      const name = t.type === 'page' ? 'page' : (/assets\/(\w+)\.worker/.exec(t.url)?.[1] ?? t.title ?? t.url);
      sessions.set(t.targetId, { sessionId, name: `${name}#${t.targetId.slice(0, 4)}` });
      if (process.env.PROBE_SAMPLING && exporting && !/page|media|points/.test(name)) {
        // Sampling heap profile of the export worker, keeping the samples of objects a full GC
        // collected (what piles up until then); scavenged objects are dropped from it.
        await send(sessionId, 'HeapProfiler.enable');
        await send(sessionId, 'HeapProfiler.startSampling', { samplingInterval: Number(process.env.PROBE_SAMPLING) > 1 ? Number(process.env.PROBE_SAMPLING) : 8192, includeObjectsCollectedByMajorGC: true, includeObjectsCollectedByMinorGC: !!process.env.PROBE_SAMPLING_ALL });
        sampled.push(sessionId);
      }
    } catch { /* gone */ }
  }
}
const peaks = {};
let exporting = false;
const sampled = [];
let traceT0 = Date.now();
let lastProgress = 0;
async function sample(tag = '') {
  await attach();
  const rows = [];
  await Promise.all([...sessions.values()].map(async (s) => {
    const h = await Promise.race([send(s.sessionId, 'Runtime.getHeapUsage'), new Promise((r) => setTimeout(() => r(null), 3000))]);
    if (!h || h.error) return;
    const js = h.usedSize + h.backingStorageSize;
    const p = (peaks[s.name] ??= { js: 0, used: 0, back: 0 });
    p.js = Math.max(p.js, js); p.used = Math.max(p.used, h.usedSize); p.back = Math.max(p.back, h.backingStorageSize);
    if (process.env.PROBE_HOOK && tag && !/page|media|points/.test(s.name)) {
      const r = await Promise.race([send(s.sessionId, 'Runtime.evaluate', { expression: 'JSON.stringify(self.__probe || null)', returnByValue: true }), new Promise((res) => setTimeout(() => res(null), 3000))]);
      const v = r?.result?.value;
      if (v && v !== 'null') rows.push(`${s.name} counters ${Object.entries(JSON.parse(v)).map(([k, e]) => `${k} ${e.n}× ${(e.bytes / MB).toFixed(1)}MB`).join(', ')}`);
    }
    if (process.env.PROBE_TRACE && !tag && !/page|media|points/.test(s.name)) say(`trace ${s.name} t ${((Date.now() - traceT0) / 1000).toFixed(1)} used ${(h.usedSize / MB).toFixed(1)} back ${(h.backingStorageSize / MB).toFixed(1)} p ${(100 * lastProgress).toFixed(0)}%`);
    rows.push(`${s.name} used ${(h.usedSize / MB).toFixed(1)} back ${(h.backingStorageSize / MB).toFixed(1)} total ${(h.totalSize / MB).toFixed(1)}`);
  }));
  if (tag) say(`${tag}: ${rows.sort().join(' | ')}`);
}
await sample('before export');
if (GC) {
  for (const s of sessions.values()) await send(s.sessionId, 'HeapProfiler.collectGarbage');
  await sample('before export, after GC');
}
for (const k of Object.keys(peaks)) delete peaks[k];

exporting = true;
async function reportSampling() {
for (const sid of sampled) {
    const r = await Promise.race([send(sid, 'HeapProfiler.stopSampling'), new Promise((res) => setTimeout(() => res(null), 20000))]);
    const prof = r?.profile;
    if (!prof) { say(`sampling: no profile ${JSON.stringify(r?.error ?? null)}`); continue; }
    // Self size per allocation site, with its two callers.
    const by = new Map();
    let total = 0;
    const site = (f) => `${f.functionName || '(anon)'} ${f.url.split('/').pop()}:${f.lineNumber + 1}:${f.columnNumber + 1}`;
    const walk = (n, stack) => {
      const st = [site(n.callFrame), ...stack].slice(0, Number(process.env.PROBE_DEPTH || 3));
      if (n.selfSize > 0) { const k = st.join(' < '); by.set(k, (by.get(k) || 0) + n.selfSize); total += n.selfSize; }
      for (const c of n.children) walk(c, st);
    };
    walk(prof.head, []);
    say(`sampling: ${(total / MB).toFixed(1)} MB sampled in all; top sites:`);
    for (const [k, v] of [...by].sort((a, b) => b[1] - a[1]).slice(0, Number(process.env.PROBE_TOP || 30))) say(`  ${(v / MB).toFixed(2)} MB  ${k}`);
  }
}
const dl = page.waitForEvent('download', { timeout: 3600000 });
await page.click('#export-button');
let done = false;
let snapped = false;
let sampledDone = false;
let sampling = false;
const progress = () => page.evaluate(() => { const p = document.getElementById('progress'); return p.hidden ? 1 : p.value / p.max; }).catch(() => 1).then((v) => (lastProgress = v));
traceT0 = Date.now();
const loop = (async () => {
  let k = 0;
  while (!done) {
    if ((await progress()) >= 1) { const m = await page.evaluate(() => document.getElementById('message').textContent); if (/fail/i.test(m)) { say(m); process.exit(1); } }
    await sample(k % 10 === 0 ? `export ${(100 * await progress()).toFixed(0)}%` : '');
    // The worker ends with the export: its profile is taken just before.
    if (sampled.length && lastProgress < 0.5) sampling = true;
    if (sampling && !sampledDone && lastProgress >= Number(process.env.PROBE_SAMPLE_UNTIL || 0.95)) { sampledDone = true; await reportSampling(); }
    k++;
    if (!snapped && (snapAt !== null || GC) && (await progress()) >= (snapAt ?? 0.5)) {
      snapped = true;
      if (GC) {
        for (const s of sessions.values()) await send(s.sessionId, 'HeapProfiler.collectGarbage');
        await sample('mid-export after GC');
      }
      if (snapAt !== null) {
        for (const s of sessions.values()) {
          chunks.set(s.sessionId, '');
          await send(s.sessionId, 'HeapProfiler.enable');
          const r = await send(s.sessionId, 'HeapProfiler.takeHeapSnapshot', { reportProgress: false });
          const text = chunks.get(s.sessionId);
          const f = `/tmp/probe-${SECONDS}s-${s.name.replace('#', '-')}.heapsnapshot`;
          writeFileSync(f, text);
          say(`snapshot ${s.name}: ${(text.length / MB).toFixed(1)} MB → ${f} ${r?.error ? JSON.stringify(r.error) : ''}`);
        }
      }
    }
    await new Promise((r) => setTimeout(r, 300));
  }
})();
const d = await dl;
done = true;
await loop;
say(`export done in ${((Date.now() - t0) / 1000).toFixed(0)} s since track start`);
const last = await page.evaluate(() => window.talkfaceDebug?.lastExport ?? null).catch(() => null);
if (last) say(`export ${last.frames} frames at ${last.fps.toFixed(1)} fps; ms a frame: ${Object.entries(last.stages || {}).map(([k, v]) => `${k} ${v.toFixed(2)}`).join(', ')}`);
for (const [k, p] of Object.entries(peaks).sort()) say(`peak ${k}: js ${(p.js / MB).toFixed(1)} (used ${(p.used / MB).toFixed(1)}, backing ${(p.back / MB).toFixed(1)})`);
say(`sum of per-target peaks ${(Object.values(peaks).reduce((s, p) => s + p.js, 0) / MB).toFixed(1)}`);
await d.delete().catch(() => {});
await context.close();
rmSync(profile, { recursive: true, force: true });
await server.stop();
process.exit(0);
