/**
 * What the page and a worker send each other, and the types that tie a worker's
 * protocol (an interface of methods, one per worker: points-protocol.ts,
 * media-protocol.ts, job-protocol.ts) to both ends: the page's `WorkerBridge`
 * (bridge.ts) and the worker's `serve` (serve.ts).
 */

/** Rejects every call in flight when its worker is terminated (cancel). */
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

/** A worker's protocol: each method takes one argument (`void`: none) and returns its result. */
export type Protocol = { [method: string]: (args: never) => unknown };
/** A worker's events (sent by the worker unasked), by name. */
export type Events = { [event: string]: unknown };

export type ArgsOf<F> = F extends (args: infer A) => unknown ? A : never;
export type ResultOf<F> = F extends (args: never) => infer R ? R : never;

/** A result whose buffers move to the page instead of being copied (see `transferring`). */
export class Transferring<T> {
  constructor(
    readonly value: T,
    readonly transfer: Transferable[],
  ) {}
}

export type Req = { id: number; method: string; args: unknown };
export type Reply =
  | { id: number; ok: true; value: unknown }
  | { id: number; ok: false; error: string }
  | { id: number; progress: Progress }
  | { event: string; data: unknown };

export function errorText(e: unknown): string {
  if (e instanceof Error) return e.message || e.name;
  return String(e);
}
