/**
 * Job worker: tracking (thesis ch. 3, points/track-video.ts) and the WebM export
 * (ch. 4 per frame, then encoding: export/webm.ts). One worker per job;
 * cancelling terminates it.
 */
import { exportWebm } from '../export/webm';
import { trackVideo } from '../points/track-video';
import type { JobApi } from './job-protocol';
import { serve } from './serve';

serve<JobApi>({ track: trackVideo, export: exportWebm });
