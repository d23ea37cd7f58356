/**
 * The worker's end of the page's `WorkerBridge`: answers each call with the
 * handler of the same name, typed by the worker's protocol (see rpc.ts).
 */
import { errorText, Transferring, type ArgsOf, type Events, type Protocol, type Req, type ResultOf } from './rpc';

export { errorText };

export interface JobContext<Ev extends Events = Events> {
  progress(done: number, total: number, note?: string): void;
  emit<E extends keyof Ev & string>(event: E, data: Ev[E], transfer?: Transferable[]): void;
}

type Answer<R> = R | Transferring<R>;

/** One handler per method of the protocol; it may hand its result's buffers over with `transferring`. */
export type Handlers<Api extends Protocol, Ev extends Events = Events> = {
  [K in keyof Api]: (
    args: ArgsOf<Api[K]>,
    ctx: JobContext<Ev>,
  ) => Answer<ResultOf<Api[K]>> | Promise<Answer<ResultOf<Api[K]>>>;
};

/** Marks a return value whose buffers move to the page instead of being copied. */
export function transferring<T>(value: T, transfer: Transferable[]): Transferring<T> {
  return new Transferring(value, transfer);
}

export function serve<Api extends Protocol, Ev extends Events = Events>(handlers: Handlers<Api, Ev>): void {
  const scope = self as unknown as DedicatedWorkerGlobalScope;
  const table = handlers as unknown as Record<string, (args: unknown, ctx: JobContext<Ev>) => unknown>;
  scope.onmessage = async (ev: MessageEvent<Req>) => {
    const { id, method, args } = ev.data;
    const ctx: JobContext<Ev> = {
      progress: (done, total, note) => scope.postMessage({ id, progress: { done, total, note } }),
      emit: (event, data, transfer = []) => scope.postMessage({ event, data }, transfer),
    };
    const h = Object.hasOwn(table, method) ? table[method] : undefined;
    try {
      if (!h) throw new Error(`unknown method ${method}`);
      const out = await h(args, ctx);
      if (id === 0) return;
      if (out instanceof Transferring) scope.postMessage({ id, ok: true, value: out.value }, out.transfer);
      else scope.postMessage({ id, ok: true, value: out });
    } catch (e) {
      if (id === 0) {
        scope.postMessage({ event: 'error', data: errorText(e) });
        return;
      }
      scope.postMessage({ id, ok: false, error: errorText(e) });
    }
  };
}
