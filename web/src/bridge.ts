/**
 * A tiny RPC bridge between the page and a Web Worker. Cancelling a job
 * terminates its worker (as squoosh does): nothing half-done survives, and the
 * next job starts a fresh worker.
 */

export class CancelledError extends Error {
  constructor() {
    super('cancelled');
    this.name = 'CancelledError';
  }
}

export interface Progress {
  done: number;
  total: number;
  note?: string;
}

type Req = { id: number; method: string; args: unknown };
type Reply =
  | { id: number; ok: true; value: unknown }
  | { id: number; ok: false; error: string }
  | { id: number; progress: Progress }
  | { event: string; data: unknown };

interface Pending {
  resolve: (v: unknown) => void;
  reject: (e: Error) => void;
  onProgress?: (p: Progress) => void;
}

export class WorkerBridge {
  private worker: Worker | null = null;
  private nextId = 1;
  private pending = new Map<number, Pending>();
  private listeners = new Map<string, (data: unknown) => void>();

  constructor(private readonly make: () => Worker) {}

  private ensure(): Worker {
    if (this.worker) return this.worker;
    const w = this.make();
    w.onmessage = (ev: MessageEvent<Reply>) => {
      const m = ev.data;
      if ('event' in m) {
        this.listeners.get(m.event)?.(m.data);
        return;
      }
      const p = this.pending.get(m.id);
      if (!p) return;
      if ('progress' in m) {
        p.onProgress?.(m.progress);
        return;
      }
      this.pending.delete(m.id);
      if (m.ok) p.resolve(m.value);
      else p.reject(new Error(m.error));
    };
    w.onerror = (ev) => {
      ev.preventDefault();
      const err = new Error(`worker failed: ${ev.message || 'unknown error'}`);
      for (const p of this.pending.values()) p.reject(err);
      this.pending.clear();
      this.worker?.terminate();
      this.worker = null;
    };
    this.worker = w;
    return w;
  }

  call<T>(method: string, args: unknown = null, transfer: Transferable[] = [], onProgress?: (p: Progress) => void): Promise<T> {
    const w = this.ensure();
    const id = this.nextId++;
    return new Promise<T>((resolve, reject) => {
      this.pending.set(id, { resolve: resolve as (v: unknown) => void, reject, onProgress });
      w.postMessage({ id, method, args } satisfies Req, transfer);
    });
  }

  /** Fire-and-forget message (no reply expected). */
  send(method: string, args: unknown = null, transfer: Transferable[] = []): void {
    this.ensure().postMessage({ id: 0, method, args } satisfies Req, transfer);
  }

  on(event: string, fn: (data: unknown) => void): void {
    this.listeners.set(event, fn);
  }

  get busy(): boolean {
    return this.pending.size > 0;
  }

  /** Terminates the worker; every call in flight rejects with CancelledError. */
  terminate(): void {
    this.worker?.terminate();
    this.worker = null;
    for (const p of this.pending.values()) p.reject(new CancelledError());
    this.pending.clear();
  }
}

// ---- worker side ----

export interface JobContext {
  progress(done: number, total: number, note?: string): void;
  emit(event: string, data: unknown, transfer?: Transferable[]): void;
}

export interface Result {
  value: unknown;
  transfer?: Transferable[];
}

export type Handler = (args: never, ctx: JobContext) => Promise<unknown> | unknown;

/** Marks a return value whose buffers move to the page instead of being copied. */
export function transferring(value: unknown, transfer: Transferable[]): Result & { __transfer: true } {
  return { value, transfer, __transfer: true };
}

export function serve(handlers: Record<string, Handler>): void {
  const scope = self as unknown as DedicatedWorkerGlobalScope;
  scope.onmessage = async (ev: MessageEvent<Req>) => {
    const { id, method, args } = ev.data;
    const ctx: JobContext = {
      progress: (done, total, note) => scope.postMessage({ id, progress: { done, total, note } }),
      emit: (event, data, transfer = []) => scope.postMessage({ event, data }, transfer),
    };
    const h = handlers[method];
    try {
      if (!h) throw new Error(`unknown method ${method}`);
      const out = await h(args as never, ctx);
      if (id === 0) return;
      if (out && typeof out === 'object' && '__transfer' in out) {
        const r = out as unknown as Result;
        scope.postMessage({ id, ok: true, value: r.value }, r.transfer ?? []);
      } else {
        scope.postMessage({ id, ok: true, value: out });
      }
    } catch (e) {
      if (id === 0) {
        scope.postMessage({ event: 'error', data: errorText(e) });
        return;
      }
      scope.postMessage({ id, ok: false, error: errorText(e) });
    }
  };
}

export function errorText(e: unknown): string {
  if (e instanceof Error) return e.message || e.name;
  return String(e);
}
