/**
 * The built-in example (`public/example/`: a photo, a synthetic video model and
 * their points files), loaded and tracked on first open; anything the user
 * loads stops and replaces it.
 */
import { clearPhoto, loadPhotoFile } from '../media/photo';
import { clearVideo, loadVideoFile } from '../media/video';
import { loadPointsFile } from '../points/points-files';
import { track } from '../points/tracking';
import { messageEl, say } from './messages';
import { setState, state, stopJob } from './store';
import { update } from './view';

const example = {
  /** Bumped by anything the user loads: a still-running example load then stops. */
  token: 0,
  /** The example is loading (and tracking). */
  running: false,
  loading: Promise.resolve() as Promise<void>,
};

let resolveReady: () => void = () => undefined;
/** Resolves once the point model is loaded and the editors exist. */
const engineReady = new Promise<void>((r) => (resolveReady = r));

/** Runs `fn` once the engine is up and any example load has stopped (user input wins over the example). */
export function afterExample(fn: () => void): void {
  example.token++;
  if (state.example && state.busy) stopJob();
  void Promise.all([engineReady, example.loading]).then(fn);
}

export function leaveExample(): void {
  if (state.example) {
    setState({ example: false });
    update();
  }
}

export function startOwn(): void {
  example.token++;
  if (state.busy) stopJob();
  clearPhoto();
  clearVideo();
  setState({ example: false });
  say('info', 'Drop a photo of a neutral face and a video model of someone talking (or record one with your webcam).');
  update();
}

async function fetchExample(path: string, kind: 'image' | 'video' | 'json'): Promise<Blob | null> {
  try {
    const r = await fetch(path);
    if (!r.ok) return null;
    const type = r.headers.get('content-type') ?? '';
    if (type.includes('text/html')) return null; // SPA fallback, not the file
    const b = await r.blob();
    if (kind === 'json') {
      JSON.parse(await b.text());
    }
    return b;
  } catch {
    return null;
  }
}

async function loadExample(): Promise<void> {
  const token = example.token;
  const stale = () => token !== example.token;
  const [photo, video] = await Promise.all([
    fetchExample('example/photo.png', 'image'),
    fetchExample('example/model.webm', 'video'),
  ]);
  if (stale()) return;
  if (!photo || !video) {
    say(
      'info',
      'Drop a photo of a neutral face and a video model of someone talking (or record one with your webcam).',
    );
    return;
  }
  const [pp, vp] = await Promise.all([
    fetchExample('example/photo.face.json', 'json'),
    fetchExample('example/model.face.json', 'json'),
  ]);
  // If the user loads something while the example is still loading, take the example's part back out.
  const undoStale = () => {
    if (state.photo?.name === 'example.png' && state.photo.bitmap === examplePhoto) clearPhoto();
    if (state.video?.file === video) clearVideo();
    update();
  };
  let examplePhoto: ImageBitmap | null = null;
  if (stale() || !(await loadPhotoFile(photo, 'example.png', true))) return;
  examplePhoto = state.photo?.bitmap ?? null;
  if (stale()) return undoStale();
  if (!(await loadVideoFile(video, 'example-model.webm', true))) return;
  if (stale()) return undoStale();
  setState({ example: true });
  if (pp) await loadPointsFile('photo', new File([pp], 'photo.face.json'));
  if (vp && !stale()) await loadPointsFile('frame', new File([vp], 'model.face.json'));
  if (stale()) {
    setState({ example: false });
    return undoStale();
  }
  update();
  const intro =
    'This is the built-in example: a photo and a synthetic talking video model. Press Play, scrub the timeline, download the WebM — or start with your own files.';
  say('info', intro);
  if (pp && vp && !state.busy) {
    // Robust: the synthetic model tracks in a second that way; guided would first run the face
    // detector on its 218 frames (half a minute on a machine without a GPU).
    await track('robust');
    if (state.example && !stale() && messageEl.dataset.level !== 'error') say('info', intro);
  }
}

/** The point model is loaded and the editors exist: input waiting for them goes on. */
export function markEngineReady(): void {
  resolveReady();
}

/** Whether the example is still loading (input then waits for it to stop: see `afterExample`). */
export function exampleBusy(): boolean {
  return example.running;
}

/** Loads the built-in example (when the app has one) and tracks it. */
export function startExample(): Promise<void> {
  example.running = true;
  example.loading = loadExample().finally(() => {
    example.running = false;
  });
  return example.loading;
}

/** Something the user loaded replaces the example, or one still loading stops. */
export function userInput(): void {
  example.token++;
}
