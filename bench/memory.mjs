// Peak memory of a page and its workers while it works, through the browser's DevTools
// protocol: JS heap (used + ArrayBuffer backing stores, Runtime.getHeapUsage) of the page and of
// every worker, wasm memories (recorded by a hook the run prepends to the worker scripts; wasm
// memory is not in the heap figures), and the proportional set size (PSS) of the renderer processes (/proc, via
// SystemInfo.getProcessInfo). Workers are attached as they appear (Target.attachToTarget,
// non-flattened, so that playwright-core's browser session can talk to them).
import { readFileSync } from 'node:fs';

const withTimeout = (p, ms) => Promise.race([p, new Promise((r) => setTimeout(() => r(null), ms))]);

/** Proportional set size of a process (shared pages split among their users), bytes. */
function pssOf(pid) {
  try {
    const m = /^Pss:\s+(\d+) kB/m.exec(readFileSync(`/proc/${pid}/smaps_rollup`, 'utf8'));
    return m ? Number(m[1]) * 1024 : 0;
  } catch {
    return 0;
  }
}

export class MemorySampler {
  constructor(browser, origin) {
    this.browser = browser;
    this.origin = origin;
    this.sessions = new Map(); // targetId → { sessionId, type }
    this.pending = new Map();
    this.nextId = 1;
    this.peak = { js: 0, wasm: 0, total: 0, pss: 0 };
    this.samples = 0;
    this.running = false;
  }

  async open() {
    this.cdp = await this.browser.newBrowserCDPSession();
    this.cdp.on('Target.receivedMessageFromTarget', (e) => {
      const m = JSON.parse(e.message);
      const p = this.pending.get(m.id);
      if (p) {
        this.pending.delete(m.id);
        p(m.error ? null : m.result);
      }
    });
    this.cdp.on('Target.detachedFromTarget', (e) => {
      for (const [k, s] of this.sessions) if (s.sessionId === e.sessionId) this.sessions.delete(k);
    });
  }

  send(sessionId, method, params = {}) {
    const id = this.nextId++;
    const p = new Promise((resolve) => this.pending.set(id, resolve));
    this.cdp.send('Target.sendMessageToTarget', { sessionId, message: JSON.stringify({ id, method, params }) }).catch(() => {
      this.pending.delete(id);
    });
    return withTimeout(p, 3000);
  }

  async attachNew() {
    const { targetInfos } = await this.cdp.send('Target.getTargets');
    for (const t of targetInfos) {
      const mine = (t.type === 'page' && t.url.startsWith(this.origin)) || t.type === 'worker';
      if (!mine || this.sessions.has(t.targetId)) continue;
      try {
        const { sessionId } = await this.cdp.send('Target.attachToTarget', { targetId: t.targetId, flatten: false });
        const name = t.type === 'page' ? 'page' : (/assets\/(\w+?)\.worker/.exec(t.url)?.[1] ?? t.url.split('/').pop());
        this.sessions.set(t.targetId, { sessionId, type: t.type, name });
      } catch {
        // gone already
      }
    }
  }

  /** Bytes of the wasm memories the target instantiated (see WASM_HOOK in run.mjs). */
  async wasmOf(sessionId) {
    const r = await this.send(sessionId, 'Runtime.evaluate', {
      expression: '(self.__benchWasm || []).reduce((s, m) => s + m.buffer.byteLength, 0)', returnByValue: true,
    });
    return r?.result?.value || 0;
  }

  /** One sample of every attached target. */
  async sample() {
    await this.attachNew();
    const per = await Promise.all([...this.sessions.values()].map(async (s) => {
      const h = await this.send(s.sessionId, 'Runtime.getHeapUsage');
      const wasm = await this.wasmOf(s.sessionId);
      return { name: s.name, js: h ? (h.usedSize || 0) + (h.backingStorageSize || 0) : 0, wasm };
    }));
    const js = per.reduce((t, x) => t + x.js, 0);
    const wasm = per.reduce((t, x) => t + x.wasm, 0);
    let pss = 0;
    try {
      const { processInfo } = await this.cdp.send('SystemInfo.getProcessInfo');
      for (const p of processInfo) if (p.type === 'renderer') pss += pssOf(p.id);
    } catch {
      pss = 0;
    }
    if (process.env.BENCH_DEBUG) console.error(`[memory] ${per.length} targets, js ${js}, wasm ${wasm}, pss ${pss}`);
    const pk = this.peak;
    pk.js = Math.max(pk.js, js);
    pk.wasm = Math.max(pk.wasm, wasm);
    if (js + wasm > pk.total) {
      // Where the peak is: each target's JS heap + ArrayBuffers and wasm memory then.
      pk.at = per.filter((x) => x.js + x.wasm > 0).map((x) => ({ target: x.name, js: x.js, wasm: x.wasm }));
    }
    pk.total = Math.max(pk.total, js + wasm);
    pk.pss = Math.max(pk.pss, pss);
    this.samples++;
  }

  /** Samples every `ms` until stop(). */
  start(ms = 300) {
    this.running = true;
    this.loop = (async () => {
      for (let i = 0; this.running; i++) {
        await this.sample().catch(() => {});
        await new Promise((r) => setTimeout(r, ms));
      }
    })();
  }

  async stop() {
    this.running = false;
    await this.loop;
    await this.sample().catch(() => {});
    return { ...this.peak, samples: this.samples };
  }

  async close() {
    await this.cdp?.detach().catch(() => {});
  }
}
