/**
 * The page's end of a worker, typed by the worker's protocol: `call('fit', {…})`
 * checks the method's name, its argument and its result. Cancelling terminates
 * the worker (as squoosh does): nothing half-done survives, every call in
 * flight rejects with `CancelledError`, and the next call starts a fresh worker.
 * A call's `signal` cancels that way when it aborts.
 */
import {
  CancelledError,
  type ArgsOf,
  type Events,
  type Progress,
  type Protocol,
  type Reply,
  type Req,
  type ResultOf,
} from './rpc';

export { CancelledError, type Progress };

export interface CallOptions {
  transfer?: Transferable[];
  onProgress?: (p: Progress) => void;
  /** Aborting it terminates the worker (the call rejects with `CancelledError`). */
  signal?: AbortSignal;
}

/** A call's argument (optional for a method that takes none) and options. */
type CallRest<A> = [A] extends [void] ? [args?: A, opts?: CallOptions] : [args: A, opts?: CallOptions];
type SendRest<A> = [A] extends [void] ? [args?: A, transfer?: Transferable[]] : [args: A, transfer?: Transferable[]];

interface Pending {
  resolve: (v: unknown) => void;
  reject: (e: Error) => void;
  onProgress?: (p: Progress) => void;
}

export class WorkerBridge<Api extends Protocol, Ev extends Events = Record<never, never>> {
  private worker: Worker | null = null;
  private nextId = 1;
  private pending = new Map<number, Pending>();
  private listeners = new Map<keyof Ev, (data: never) => void>();

  constructor(private readonly make: () => Worker) {}

  private ensure(): Worker {
    if (this.worker) return this.worker;
    const w = this.make();
    w.onmessage = (ev: MessageEvent<Reply>) => {
      const m = ev.data;
      if ('event' in m) {
        this.listeners.get(m.event)?.(m.data as never);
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

  call<K extends keyof Api & string>(method: K, ...rest: CallRest<ArgsOf<Api[K]>>): Promise<ResultOf<Api[K]>> {
    const [args, opts = {}] = rest;
    const { transfer = [], onProgress, signal } = opts;
    if (signal?.aborted) return Promise.reject(new CancelledError());
    const w = this.ensure();
    const id = this.nextId++;
    return new Promise<ResultOf<Api[K]>>((resolve, reject) => {
      const abort = () => this.terminate();
      signal?.addEventListener('abort', abort, { once: true });
      const done = () => signal?.removeEventListener('abort', abort);
      this.pending.set(id, {
        resolve: (v) => {
          done();
          resolve(v as ResultOf<Api[K]>);
        },
        reject: (e) => {
          done();
          reject(e);
        },
        onProgress,
      });
      w.postMessage({ id, method, args: args ?? null } satisfies Req, transfer);
    });
  }

  /** A message with no reply (a failure comes back as the `error` event). */
  send<K extends keyof Api & string>(method: K, ...rest: SendRest<ArgsOf<Api[K]>>): void {
    const [args, transfer = []] = rest;
    this.ensure().postMessage({ id: 0, method, args: args ?? null } satisfies Req, transfer);
  }

  on<E extends keyof Ev & string>(event: E, fn: (data: Ev[E]) => void): void {
    this.listeners.set(event, fn as (data: never) => void);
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
