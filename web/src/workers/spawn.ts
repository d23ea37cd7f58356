/** The page's workers, each typed by its protocol. Vite bundles each `*.worker.ts` as its own chunk. */
import { WorkerBridge } from './bridge';
import type { JobApi } from './job-protocol';
import type { MediaApi, MediaEvents } from './media-protocol';
import type { PointsApi } from './points-protocol';

const newPointsWorker = () =>
  new Worker(new URL('./points.worker.ts', import.meta.url), { type: 'module', name: 'points' });
const newMediaWorker = () =>
  new Worker(new URL('./media.worker.ts', import.meta.url), { type: 'module', name: 'media' });
const newJobWorker = () => new Worker(new URL('./job.worker.ts', import.meta.url), { type: 'module', name: 'job' });

/** The point-model calls of the editors: one worker for the page's life. */
export const pointsBridge = new WorkerBridge<PointsApi>(newPointsWorker);

/** A media worker for one video model. */
export const mediaBridge = () => new WorkerBridge<MediaApi, MediaEvents>(newMediaWorker);

/** A job worker for one tracking or export. */
export const jobBridge = () => new WorkerBridge<JobApi>(newJobWorker);
