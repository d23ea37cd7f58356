/**
 * talkface page: the thesis's workflow (§5.1) in the browser. Photo and video
 * model in, 26 points on each (box → template, drag, symmetry), tracking in a
 * worker, a timeline with MW0/MH0/state (Fig. 3.5), playback side by side, and
 * a WebM download. The engine runs only in workers (see bridge.ts, engine.ts).
 * The selector contract is listed in web/README.md.
 */
import './style.css';
import { CancelledError, WorkerBridge, type Progress } from './bridge';
import { PointsEditor, type PointModelInfo } from './editor';
import { faceFileText, orderPoints, parseFaceFile } from './facefile';
import { Timeline } from './timeline';
import { openRecorder } from './recorder';
import { placePoints, warmDetector, type Placement } from './autoplace';
import type { ExportArgs, ExportOutput, TrackOutput } from './job.worker';
import { exportFileName, removeExportFile, sweepExportFiles } from './export-store';
import { serveTracks } from './track-feed';
import type { VideoInfo } from './video-io';
import type { TrackMode } from './engine';
import { detectEveryFrame, GuideUnavailableError, type GuidePass } from './guide-pass';

/** Photos larger than this on a side are scaled down (the export has the photo's size; bigger encodes very slowly). */
export const MAX_PHOTO_SIDE = 2048;
const PHOTO_TYPES = ['image/jpeg', 'image/png', 'image/webp'];

const $ = <T extends HTMLElement = HTMLElement>(id: string): T => {
  const el = document.getElementById(id);
  if (!el) throw new Error(`missing #${id}`);
  return el as T;
};

// ---------------------------------------------------------------- workers

const newPointsWorker = () => new Worker(new URL('./points.worker.ts', import.meta.url), { type: 'module', name: 'points' });
const newMediaWorker = () => new Worker(new URL('./media.worker.ts', import.meta.url), { type: 'module', name: 'media' });
const newJobWorker = () => new Worker(new URL('./job.worker.ts', import.meta.url), { type: 'module', name: 'job' });

const pointsBridge = new WorkerBridge(newPointsWorker);
let media: WorkerBridge | null = null;
let job: WorkerBridge | null = null;
let probing: WorkerBridge | null = null;
/** Guided tracking's detector pass on this thread (before the tracking job starts). */
let guiding: GuidePass | null = null;

/** Stops the running job (and guided tracking's detector pass). */
function stopJob(): void {
  guiding?.terminate();
  job?.terminate();
}

// ---------------------------------------------------------------- state

interface Photo {
  bitmap: ImageBitmap;
  rgba: Uint8Array;
  width: number;
  height: number;
  name: string;
  original: { width: number; height: number };
}

interface Video {
  file: Blob;
  name: string;
  info: VideoInfo;
}

const S = {
  model: null as PointModelInfo | null,
  photo: null as Photo | null,
  video: null as Video | null,
  refIndex: 0,
  refPoints: null as Float32Array | null,
  tracks: null as TrackOutput | null,
  current: 0,
  busy: null as null | 'track' | 'export',
  example: false,
  audio: null as AudioBuffer | null,
  audioStart: 0,
};

// ---------------------------------------------------------------- messages & progress

const messageEl = $('message');
function say(level: 'error' | 'warning' | 'info', text: string): void {
  messageEl.dataset.level = level;
  messageEl.textContent = text;
}
function clearMessage(): void {
  messageEl.textContent = '';
  messageEl.dataset.level = 'info';
}

const progressEl = $<HTMLProgressElement>('progress');
const progressLabel = $('progress-label');
const cancelButton = $<HTMLButtonElement>('cancel-button');
function showProgress(task: string, p: Progress | null, label = ''): void {
  progressEl.hidden = false;
  progressEl.dataset.task = task;
  cancelButton.hidden = false;
  if (p) {
    progressEl.max = Math.max(1, p.total);
    progressEl.value = Math.min(p.done, p.total);
    progressLabel.textContent = `${label} ${p.done} / ${p.total}`;
  } else {
    progressEl.max = 1;
    progressEl.value = 0;
    progressLabel.textContent = label;
  }
}
function hideProgress(): void {
  progressEl.hidden = true;
  delete progressEl.dataset.task;
  progressEl.value = 0;
  cancelButton.hidden = true;
  progressLabel.textContent = '';
}

// ---------------------------------------------------------------- editors

const photoCanvas = $<HTMLCanvasElement>('photo-canvas');
const frameCanvas = $<HTMLCanvasElement>('frame-canvas');
const resultCanvas = $<HTMLCanvasElement>('result-canvas');
let photoEditor: PointsEditor;
let frameEditor: PointsEditor;
let activeEditor: PointsEditor | null = null;

function makeEditors(model: PointModelInfo): void {
  photoEditor = new PointsEditor(photoCanvas, model, {
    fitBox: (x0, y0, x1, y1) => pointsBridge.call<Float32Array>('fit', { x0, y0, x1, y1 }),
    changed: (p) => {
      photoVersion++;
      if (p) hideDetectChip('photo');
      void checkProblems('photo');
      pushComposer();
    },
    focus: () => (activeEditor = photoEditor),
  });
  frameEditor = new PointsEditor(frameCanvas, model, {
    fitBox: (x0, y0, x1, y1) => pointsBridge.call<Float32Array>('fit', { x0, y0, x1, y1 }),
    changed: (p) => {
      if (S.current !== S.refIndex) return;
      refVersion++;
      if (p) hideDetectChip('frame');
      S.refPoints = p ? p.slice() : null;
      invalidateTracks();
      void checkProblems('frame');
      pushComposer();
    },
    focus: () => (activeEditor = frameEditor),
  });
  const boxButtons: [PointsEditor, string][] = [[photoEditor, 'photo-box-button'], [frameEditor, 'frame-box-button']];
  for (const [ed, id] of boxButtons) {
    const b = $<HTMLButtonElement>(id);
    b.setAttribute('aria-pressed', 'false');
    ed.onModeChange = (m) => b.setAttribute('aria-pressed', String(m === 'box'));
    b.addEventListener('click', () => {
      activeEditor = ed;
      ed.startBox();
    });
  }
  for (const [ed, pre] of [[photoEditor, 'photo'], [frameEditor, 'frame']] as const) {
    $(`${pre}-undo`).addEventListener('click', () => ed.undo());
    $(`${pre}-redo`).addEventListener('click', () => ed.redo());
    $(`${pre}-zoom-in`).addEventListener('click', () => ed.zoomBy(1.5));
    $(`${pre}-zoom-out`).addEventListener('click', () => ed.zoomBy(1 / 1.5));
    $(`${pre}-zoom-fit`).addEventListener('click', () => ed.fit());
    const snap = $<HTMLInputElement>(`${pre}-snap`);
    snap.addEventListener('change', () => (ed.snap = snap.checked));
    $(`${pre}-sym-button`).addEventListener('click', async () => {
      if (!ed.points) return say('warning', 'Place the points first (draw a box around the lips or load a points file).');
      if (ed === frameEditor && S.current !== S.refIndex) return;
      ed.setPoints(await pointsBridge.call<Float32Array>('symmetrize', { xy: ed.points }));
    });
  }
  $('photo-save').addEventListener('click', () => savePoints('photo'));
  $('frame-save').addEventListener('click', () => savePoints('frame'));
  $('photo-detect-button').addEventListener('click', () => {
    activeEditor = photoEditor;
    sayFinding('photo', 'info', '');
    void autoPlace('photo', true);
  });
  $('frame-detect-button').addEventListener('click', () => {
    activeEditor = frameEditor;
    sayFinding('frame', 'info', '');
    void autoPlace('frame', true);
  });
}

// ---------------------------------------------------------------- automatic placement

type Which = 'photo' | 'frame';
type Level = 'error' | 'warning' | 'info';
type DetectState = 'running' | 'placed' | 'none' | 'unavailable' | 'kept';

/** Bumped by every change of the photo's / reference frame's points made by the user (file, box, drag, undo…). */
let photoVersion = 0;
let refVersion = 0;

interface DetectRun {
  /** The last run asked for (runs queue: one image at a time). */
  running: Promise<void> | null;
  /** Bumped by every run asked for and by every new image: only the newest run shows its state. */
  gen: number;
}
const photoDetect: DetectRun = { running: null, gen: 0 };
const frameDetect: DetectRun = { running: null, gen: 0 };
const detectRun = (which: Which): DetectRun => (which === 'photo' ? photoDetect : frameDetect);

/**
 * The automatic placement's state, for people (a chip on the image) and
 * scripts (`data-detect` on the Detect button): `running`, then `placed`,
 * `none` (no face found), `unavailable` (no detector here) or `kept` (the
 * user placed points meanwhile, or the image changed: nothing was changed).
 * No attribute: nothing was tried on this image. A chip stays up after
 * `none` / `unavailable` until points are placed.
 */
function setDetect(which: Which, st: DetectState | null, chip = ''): void {
  const button = $<HTMLButtonElement>(`${which}-detect-button`);
  const el = $(`${which}-detect-status`);
  if (st) button.dataset.detect = st;
  else delete button.dataset.detect;
  button.setAttribute('aria-busy', String(st === 'running'));
  el.dataset.state = st ?? '';
  el.textContent = st === 'running' ? 'Finding the face…' : chip;
  el.hidden = !el.textContent;
  $(`${which}-box-button`).classList.toggle('suggest', !!chip && (st === 'none' || st === 'unavailable'));
  update();
}

function hideDetectChip(which: Which): void {
  const el = $(`${which}-detect-status`);
  if (el.dataset.state !== 'running') el.hidden = true;
  $(`${which}-box-button`).classList.remove('suggest');
}

/** A new image (or none): forget the last placement's state; a run still going ends unseen. */
function resetDetect(which: Which): void {
  detectRun(which).gen++;
  pendingNote[which] = null;
  setDetect(which, null);
}

/** A load's message that waits for its placement: replaced by load + result while it is still shown. */
const pendingNote: Record<Which, { text: string; level: Level; prefix: string } | null> = { photo: null, frame: null };
const LEVELS: Level[] = ['info', 'warning', 'error'];
const maxLevel = (a: Level, b: Level): Level => (LEVELS.indexOf(a) >= LEVELS.indexOf(b) ? a : b);

/** Says `prefix + " Finding the face…"` and remembers it for `sayPlaced`. */
function sayFinding(which: Which, level: Level, prefix: string): void {
  const text = `${prefix} Finding the face${which === 'frame' ? ' on the reference frame' : ''}…`.trim();
  pendingNote[which] = { text, level, prefix };
  say(level, text);
}

/** Takes back a "Finding the face…" still shown: the load's message alone stays (or none). */
function dropNote(which: Which): void {
  const note = pendingNote[which];
  pendingNote[which] = null;
  if (!note || messageEl.textContent !== note.text) return;
  if (note.prefix) say(note.level, note.prefix);
  else clearMessage();
}

/** The placement's result in #message, without hiding a newer, more important message. */
function sayPlaced(which: Which, level: Level, result: string): void {
  const note = pendingNote[which];
  pendingNote[which] = null;
  const cur = messageEl.textContent ?? '';
  const curLevel = (messageEl.dataset.level as Level) || 'info';
  if (note && cur === note.text) say(maxLevel(note.level, level), `${note.prefix} ${result}`.trim());
  else if (!cur || curLevel === 'info') say(level, result);
  else if (curLevel === 'warning') say(maxLevel(curLevel, level), `${cur} ${result}`);
  // After an error, the error stays; the chip on the image tells the result.
}

/** Lets the page paint (the new image, the chip) before the detector takes the main thread. */
function nextPaint(): Promise<void> {
  return new Promise((r) => {
    const t = setTimeout(r, 100);
    requestAnimationFrame(() => {
      clearTimeout(t);
      setTimeout(r, 0);
    });
  });
}

/** The score (see detect/mapping.ts `plausibility`) under which the points come with a warning. */
const DOUBTFUL_SCORE = 0.5;
/**
 * Frontality (see autoplace.ts) under which found points are not symmetrized:
 * the mirror adjustment of §4.2.2 assumes a frontal face, and on a turned one
 * (the Mona Lisa, 0.75) it moves points off the lips by several pixels
 * (measured: 1.9 px mean error against the reference as found, 3.7 px
 * symmetrized; the frontal woman-frontal.jpg: 2.1 px either way).
 */
const SYMMETRIC_FRONTALITY = 0.8;

/**
 * Automatic first placement (issue 4 part 1) on the photo or on the video
 * model's reference frame: Face Mesh on the main thread, then the engine's
 * symmetry adjustment (§4.2.2) when the panel's Symmetry toggle is on. One
 * undoable step. Nothing changes when the user places points meanwhile (a
 * file, a box, a drag), or when the image or reference frame changes.
 * `explicit`: the Detect button (replaces existing points); otherwise a load,
 * which does nothing where points are already placed.
 */
function autoPlace(which: Which, explicit: boolean): Promise<void> {
  const run = detectRun(which);
  const gen = ++run.gen;
  const show = (st: DetectState, chip = '') => {
    if (run.gen === gen) setDetect(which, st, chip);
  };
  show('running');
  const p: Promise<void> = (run.running ?? Promise.resolve())
    .then(() => placeOn(which, explicit, show, () => run.gen !== gen))
    .catch((e) => {
      show('unavailable', 'Automatic placement failed: use ▭ Box');
      console.error(e);
    })
    .finally(() => {
      if (run.running === p) run.running = null;
      // Nothing placed (the user did, or the image changed): "Finding the face…" must not stay up.
      if (run.gen === gen) dropNote(which);
      update();
    });
  run.running = p;
  update();
  return p;
}

async function placeOn(
  which: Which, explicit: boolean, show: (st: DetectState, chip?: string) => void, superseded: () => boolean,
): Promise<void> {
  const isPhoto = which === 'photo';
  const ed = isPhoto ? photoEditor : frameEditor;
  const photo = S.photo;
  const video = S.video;
  const bridge = media;
  const ref = S.refIndex;
  if ((isPhoto ? !photo : !video || !bridge) || (!explicit && (isPhoto ? photoEditor.points : S.refPoints))) {
    return show('kept');
  }
  const version = () => (isPhoto ? photoVersion : refVersion);
  const v0 = version();
  const stale = () => superseded() || version() !== v0
    || (isPhoto ? S.photo !== photo : S.video !== video || S.refIndex !== ref || media !== bridge || S.busy === 'track');
  let source: ImageBitmap | null = null;
  let out: Placement;
  try {
    await nextPaint();
    if (stale()) return show('kept');
    source = isPhoto
      ? await createImageBitmap(photo!.bitmap)
      : (await bridge!.call<{ bitmap: ImageBitmap }>('still', { index: ref })).bitmap;
    out = await placePoints(source, () => !stale());
  } catch (e) {
    if (stale() || e instanceof CancelledError) return show('kept');
    out = { kind: 'unavailable', reason: `the ${isPhoto ? 'photo' : 'reference frame'} could not be read (${errText(e)})` };
  } finally {
    source?.close();
  }
  if (out.kind === 'found') {
    let pts = out.points;
    const symmetry = $<HTMLInputElement>(`${which}-snap`).checked;
    const turned = out.frontality < SYMMETRIC_FRONTALITY;
    if (symmetry && !turned) {
      try {
        pts = await pointsBridge.call<Float32Array>('symmetrize', { xy: pts });
      } catch {
        /* keep them as found */
      }
    }
    if (!isPhoto && !stale() && S.current !== S.refIndex) {
      // The user scrubbed away meanwhile: the points go on the reference frame, shown again.
      player.pause();
      await seek(S.refIndex, true);
    }
    if (stale()) return show('kept');
    ed.setPoints(pts);
    show('placed');
    const where = isPhoto ? 'on the face' : 'on the reference frame';
    const next = isPhoto ? '' : ', then track';
    const asFound = symmetry && turned ? ' (the face is turned, so they were left as found, not symmetrized)' : '';
    if (out.score < DOUBTFUL_SCORE) {
      sayPlaced(which, 'warning', `26 points placed ${where} automatically${asFound}, but the face looks turned or partly cut off: check them carefully (drag to adjust, or ▭ Box)${next}.`);
    } else {
      sayPlaced(which, 'info', `26 points placed ${where} automatically${asFound}: check them and drag any that are off (Ctrl+Z undoes)${next}.`);
    }
    return;
  }
  if (out.kind === 'stale' || stale()) return show('kept');
  const place = isPhoto ? 'in the photo' : 'on the reference frame';
  const box = isPhoto ? '▭ Box' : '▭ Box on the video model';
  if (out.kind === 'none') {
    show('none', 'No face found: use ▭ Box');
    sayPlaced(which, 'warning', `No face found ${place}: draw a box around the lips (${box}), then adjust the points.`);
  } else {
    show('unavailable', 'Automatic placement unavailable: use ▭ Box');
    const reason = out.reason.replace(/:\s*place the points by hand\.?$/i, '');
    sayPlaced(which, 'warning', `Automatic placement is not available (${reason}): draw a box around the lips (${box}), then adjust the points.`);
  }
}

async function checkProblems(which: 'photo' | 'frame'): Promise<void> {
  const ed = which === 'photo' ? photoEditor : frameEditor;
  const list = $(`${which}-problems`);
  list.textContent = '';
  if (!ed.points || !ed.imageWidth) return;
  if (which === 'frame' && S.current !== S.refIndex) return;
  let text = '';
  try {
    text = await pointsBridge.call<string>('problems', { xy: ed.points, width: ed.imageWidth, height: ed.imageHeight });
  } catch (e) {
    text = errText(e);
  }
  list.textContent = '';
  for (const line of text.split('\n').filter(Boolean)) {
    const li = document.createElement('li');
    li.textContent = line;
    list.append(li);
  }
}

function savePoints(which: 'photo' | 'frame'): void {
  const ed = which === 'photo' ? photoEditor : frameEditor;
  const pts = which === 'photo' ? ed.points : S.refPoints;
  if (!pts || !S.model) return say('warning', 'There are no points to save yet.');
  const base = which === 'photo' ? baseName(S.photo?.name ?? 'photo') : `${baseName(S.video?.name ?? 'video')}-frame${S.refIndex}`;
  const w = which === 'photo' ? S.photo!.width : S.video!.info.width;
  const h = which === 'photo' ? S.photo!.height : S.video!.info.height;
  download(new Blob([faceFileText(pts, S.model.names, w, h)], { type: 'application/json' }), `${base}.face.json`);
}

async function loadPointsFile(which: 'photo' | 'frame', file: File): Promise<boolean> {
  if (!S.model) return false;
  const isPhoto = which === 'photo';
  if (isPhoto && !S.photo) {
    say('warning', 'Load a photo before its points file.');
    return false;
  }
  if (!isPhoto && !S.video) {
    say('warning', 'Load a video model before its points file.');
    return false;
  }
  try {
    const text = await file.text();
    const w = isPhoto ? S.photo!.width : S.video!.info.width;
    const h = isPhoto ? S.photo!.height : S.video!.info.height;
    const part = parseFaceFile(text, S.model.names, w, h, isPhoto ? S.photo!.original : undefined);
    const pts = part.complete
      ? orderPoints(part, S.model.names)
      : await pointsBridge.call<Float32Array>('fill', { names: part.names, xy: part.xy });
    if (isPhoto) {
      photoEditor.setPoints(pts);
    } else {
      if (S.current !== S.refIndex) await seek(S.refIndex);
      frameEditor.setPoints(pts);
    }
    const filled = part.complete ? '' : ` (${part.names.length} given, the other ${S.model.names.length - part.names.length} filled from the template)`;
    say('info', `Loaded ${isPhoto ? 'photo' : 'reference-frame'} points from ${file.name}${filled}.`);
    return true;
  } catch (e) {
    say('error', `${file.name}: ${errText(e)}`);
    return false;
  }
}

// ---------------------------------------------------------------- photo

/** `quiet`: the built-in example's own load (no message; no automatic placement, it ships its points). */
async function loadPhotoFile(file: Blob, name: string, quiet = false): Promise<boolean> {
  if (S.busy && S.example) await cancelJob();
  if (S.busy === 'export') {
    say('warning', 'Wait for the export to finish (or cancel it) before changing the photo.');
    return false;
  }
  let bmp: ImageBitmap;
  try {
    bmp = await createImageBitmap(file, { colorSpaceConversion: 'none' });
  } catch {
    say('error', `“${name}” is not an image talkface can read. Use a JPEG, PNG or WebP photo.`);
    return false;
  }
  const original = { width: bmp.width, height: bmp.height };
  let note = '';
  if (file.type && !PHOTO_TYPES.includes(file.type)) note = ` (${file.type} read as an image)`;
  if (Math.max(bmp.width, bmp.height) > MAX_PHOTO_SIDE) {
    const k = MAX_PHOTO_SIDE / Math.max(bmp.width, bmp.height);
    const w = Math.max(2, Math.round(bmp.width * k));
    const h = Math.max(2, Math.round(bmp.height * k));
    const small = await createImageBitmap(bmp, { resizeWidth: w, resizeHeight: h, resizeQuality: 'high' });
    bmp.close();
    bmp = small;
    note = `: it is ${original.width}×${original.height}, so it was scaled down to ${w}×${h} (at most ${MAX_PHOTO_SIDE} px on a side; the video has the photo's size)`;
  }
  const c = new OffscreenCanvas(bmp.width, bmp.height);
  const ctx = c.getContext('2d', { willReadFrequently: true })!;
  ctx.drawImage(bmp, 0, 0);
  const d = ctx.getImageData(0, 0, bmp.width, bmp.height).data;
  const old = S.photo;
  S.photo = { bitmap: bmp, rgba: new Uint8Array(d.buffer), width: bmp.width, height: bmp.height, name, original };
  photoEditor.clearHistory();
  photoEditor.setImage(bmp, bmp.width, bmp.height);
  photoEditor.setPoints(null, false);
  old?.bitmap.close();
  $('photo-stage').classList.add('has-image');
  $('photo-name').textContent = name;
  $('photo-dims').textContent = `${bmp.width}×${bmp.height}`;
  $('photo-problems').textContent = '';
  media?.send('setPhoto', { rgba: S.photo.rgba, width: S.photo.width, height: S.photo.height });
  pushComposer();
  drawResult(null);
  resetDetect('photo');
  if (!quiet) {
    sayFinding('photo', note.startsWith(':') ? 'warning' : 'info', `Photo “${name}” loaded${note}.`);
    void autoPlace('photo', false);
  }
  update();
  return true;
}

// ---------------------------------------------------------------- video

async function loadVideoFile(file: Blob, name: string, quiet = false): Promise<boolean> {
  if (S.busy && S.example) await cancelJob();
  if (S.busy) {
    say('warning', 'Wait for the current job to finish (or cancel it) before changing the video model.');
    return false;
  }
  player.pause();
  const next = new WorkerBridge(newMediaWorker);
  let info: VideoInfo;
  try {
    probing = next;
    showProgress('probe', null, 'reading video…');
    const r = await next.call<{ info: VideoInfo }>('open', { file });
    info = r.info;
  } catch (e) {
    next.terminate();
    hideProgress();
    if (e instanceof CancelledError) say('info', 'Reading the video was cancelled.');
    else say('error', `“${name}”: ${errText(e)}`);
    return false;
  } finally {
    probing = null;
  }
  hideProgress();
  media?.terminate();
  media = next;
  media.on('frame', (d) => player.onFrame(d as PlayFrame));
  media.on('ended', () => undefined);
  S.video = { file, name, info };
  S.refIndex = 0;
  S.refPoints = null;
  S.current = 0;
  S.audio = null;
  invalidateTracks();
  frameEditor.clearHistory();
  frameEditor.setPoints(null, false);
  if (S.photo) media.send('setPhoto', { rgba: S.photo.rgba.slice(), width: S.photo.width, height: S.photo.height });
  $('video-name').textContent = name;
  $('frame-dims').textContent = `${info.width}×${info.height} · ${info.frameCount} frames · ${fmt(info.fps)} fps${info.hasAudio ? '' : ' · no audio'}`;
  const slider = $<HTMLInputElement>('frame-slider');
  slider.max = String(info.frameCount - 1);
  slider.value = '0';
  timeline.frameCount = info.frameCount;
  timeline.reference = 0;
  timeline.current = 0;
  $('frame-stage').classList.add('has-image');
  await seek(0, true);
  void loadAudio(media);
  resetDetect('frame');
  if (!quiet) {
    if (!info.timestampsValid) sayFinding('frame', 'warning', `The frames of “${name}” carry no usable timestamps (a broken file): talkface spaces its ${info.frameCount} frames at ${fmt(info.fps)} fps; seeking is slower. Re-encoding the file fixes this.`);
    else if (info.truncatedFrom) sayFinding('frame', 'warning', `“${name}” looks truncated: its header announces ${fmt(info.truncatedFrom)} s but only ${fmt(info.duration)} s (${info.frameCount} frames) can be read. talkface uses what is there.`);
    else if (!info.hasAudio) sayFinding('frame', 'warning', `Video model “${name}” has no audio: the talking photo will be silent.`);
    else if (!info.audioDecodable) sayFinding('frame', 'warning', `The audio of “${name}” (${info.audioCodec}) cannot be decoded in this browser: playback and export will be silent.`);
    else sayFinding('frame', 'info', `Video model “${name}” loaded: ${info.frameCount} frames at ${fmt(info.fps)} fps.`);
    void autoPlace('frame', false);
  }
  (window as unknown as { talkfaceDebug: object }).talkfaceDebug = { frameCount: info.frameCount, fps: info.fps, hasAudio: info.hasAudio };
  update();
  return true;
}

/** Frees an ArrayBuffer's memory at once (`ArrayBuffer.prototype.transfer` detaches it); no-op where unsupported. */
function release(b: ArrayBuffer): void {
  (b as ArrayBuffer & { transfer?: (length: number) => ArrayBuffer }).transfer?.(0);
}

async function loadAudio(bridge: WorkerBridge): Promise<void> {
  if (!S.video?.info.hasAudio || !S.video.info.audioDecodable) return;
  try {
    const a = await bridge.call<{ sampleRate: number; channels: Float32Array[]; start: number } | null>('audio');
    if (!a || bridge !== media || !a.channels.length || !a.channels[0].length) return;
    const buf = new AudioBuffer({ length: a.channels[0].length, numberOfChannels: a.channels.length, sampleRate: a.sampleRate });
    a.channels.forEach((ch, i) => buf.copyToChannel(ch as Float32Array<ArrayBuffer>, i));
    // The track now lives in the AudioBuffer: the decoded channels (4 bytes a sample, 55 MB for
    // 5 minutes at 48 kHz) are released now rather than whenever this thread next collects.
    for (const ch of a.channels) release(ch.buffer as ArrayBuffer);
    S.audio = buf;
    S.audioStart = a.start;
  } catch (e) {
    if (!(e instanceof CancelledError)) say('warning', `The audio could not be decoded for playback: ${errText(e)}`);
  }
}

// ---------------------------------------------------------------- frames

interface FrameReply {
  index: number;
  frame: ImageBitmap;
  result: ImageBitmap | null;
  composeError?: string | null;
}
let frameInFlight = false;
let framePending: number | null = null;

/** Shows frame i (coalesces requests while one is being decoded). */
async function seek(i: number, force = false): Promise<void> {
  if (!S.video || !media) return;
  const n = S.video.info.frameCount;
  i = Math.max(0, Math.min(n - 1, Math.round(i)));
  if (i === S.current && !force && frameEditor.imageWidth) {
    // still refresh the result (points may have changed)
  }
  S.current = i;
  updateFrameUi();
  if (frameInFlight) {
    framePending = i;
    return;
  }
  frameInFlight = true;
  try {
    const bridge = media;
    const r = await bridge.call<FrameReply>('frame', { index: i });
    if (bridge === media) showFrame(r);
  } catch (e) {
    if (!(e instanceof CancelledError)) say('error', `Frame ${i + 1}: ${errText(e)}`);
  } finally {
    frameInFlight = false;
  }
  if (framePending !== null) {
    const p = framePending;
    framePending = null;
    await seek(p, true);
  }
}

let frameBitmap: ImageBitmap | null = null;
function showFrame(r: FrameReply): void {
  if (!S.video) return;
  frameBitmap?.close();
  frameBitmap = r.frame;
  frameEditor.setImage(r.frame, S.video.info.width, S.video.info.height, true);
  applyFramePoints(r.index);
  drawResult(r.result);
  if (r.composeError !== undefined) {
    const list = $('result-problems');
    list.textContent = '';
    if (r.composeError) {
      const li = document.createElement('li');
      li.textContent = `The talking photo cannot be made with these points: ${r.composeError}`;
      list.append(li);
    }
  }
}

function applyFramePoints(i: number): void {
  const isRef = i === S.refIndex;
  frameEditor.setEditable(isRef && S.busy !== 'track');
  if (isRef) frameEditor.setPoints(S.refPoints, false);
  else if (S.tracks) frameEditor.setPoints(S.tracks.points.subarray(i * 52, i * 52 + 52), false);
  else frameEditor.setPoints(null, false);
}

let resultBitmap: ImageBitmap | null = null;
function drawResult(bmp: ImageBitmap | null): void {
  const stage = $('result-stage');
  resultBitmap?.close();
  resultBitmap = bmp;
  const src: CanvasImageSource | null = bmp ?? S.photo?.bitmap ?? null;
  const c = resultCanvas.getContext('2d')!;
  const r = resultCanvas.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  resultCanvas.width = Math.max(1, Math.round(r.width * dpr));
  resultCanvas.height = Math.max(1, Math.round(r.height * dpr));
  c.clearRect(0, 0, resultCanvas.width, resultCanvas.height);
  if (!src || !S.photo) {
    stage.classList.remove('has-image');
    return;
  }
  stage.classList.add('has-image');
  stage.style.setProperty('--aspect', `${S.photo.width} / ${S.photo.height}`);
  const k = Math.min(resultCanvas.width / S.photo.width, resultCanvas.height / S.photo.height);
  const w = S.photo.width * k;
  const h = S.photo.height * k;
  c.drawImage(src, (resultCanvas.width - w) / 2, (resultCanvas.height - h) / 2, w, h);
}

function updateFrameUi(): void {
  const n = S.video?.info.frameCount ?? 0;
  $<HTMLInputElement>('frame-slider').value = String(S.current);
  $('frame-label').textContent = n ? `${S.current + 1} / ${n}` : '– / –';
  $('ref-label').textContent = `Reference frame: ${S.refIndex + 1}${S.current === S.refIndex ? ' (shown, editable)' : ''}`;
  $<HTMLButtonElement>('set-ref-button').disabled = !S.video || S.current === S.refIndex || !!S.busy;
  timeline.current = S.current;
  timeline.reference = S.refIndex;
  timeline.render();
}

let composerTimer = 0;
/** Tells the media worker which points the display compositor uses (debounced). */
function pushComposer(): void {
  clearTimeout(composerTimer);
  composerTimer = window.setTimeout(() => {
    if (!media) return;
    const ok = S.photo && photoEditor.points && S.refPoints;
    media.send('setComposer', ok ? {
      photoPoints: photoEditor.points!.slice(), refPoints: S.refPoints!.slice(), refIndex: S.refIndex,
      edge: edgeValue(), hEdge: hEdgeValue(),
    } : null);
    if (!player.playing) void seek(S.current, true);
  }, 60);
}

/** Closes the channel the media worker reads the tracks from (see `showTracksInPreview`). */
let stopPreviewTracks: (() => void) | null = null;

/**
 * Lets the media worker read `S.tracks` chunk by chunk (track-feed.ts), or tells it there are
 * none: the page keeps the only copy (issue 5: 5 minutes of tracks are ≈ 2 MB).
 */
function showTracksInPreview(): void {
  stopPreviewTracks?.();
  stopPreviewTracks = null;
  if (!media) return;
  if (!S.tracks) {
    media.send('setTracks', null);
    return;
  }
  const served = serveTracks(S.tracks.points, S.tracks.head);
  stopPreviewTracks = served.stop;
  media.send('setTracks', { tracks: served.tracks }, [served.tracks.port]);
}

function invalidateTracks(): void {
  if (S.tracks) {
    S.tracks = null;
    showTracksInPreview();
  }
  timeline.series = null;
  timeline.render();
  update();
}

// ---------------------------------------------------------------- tracking

/** `only`: this mode instead of the Tracking menu's (the built-in example tracks as `robust`). */
async function track(only?: TrackMode): Promise<void> {
  if (!S.video || S.busy) return;
  if (!S.refPoints && frameDetect.running) {
    await frameDetect.running;
    if (!S.video || S.busy) return;
  }
  if (!S.refPoints) {
    say('warning', `Place the 26 points on the reference frame first: “Box around lips” on the video model, then adjust; or load its points file.`);
    return;
  }
  player.pause();
  const t0 = performance.now();
  S.busy = 'track';
  update();
  let mode = only ?? modeValue();
  let guide: Float32Array | undefined;
  let guideRigid: Float32Array | undefined;
  let fallback = '';
  try {
    if (mode === 'guided') {
      const video = S.video;
      showProgress('track', { done: 0, total: video.info.frameCount }, 'finding the face in every frame');
      guiding = detectEveryFrame(video.file, (done, total) => showProgress('track', { done, total }, 'finding the face in every frame'));
      try {
        const g = await guiding.result;
        if (g.found === 0) {
          mode = 'robust';
          fallback = 'The face detector found no face in the video model, so it was tracked without guidance (robust).';
        } else {
          guide = g.points;
          guideRigid = g.rigid;
        }
      } catch (e) {
        if (!(e instanceof GuideUnavailableError)) throw e;
        mode = 'robust';
        fallback = `The face detector cannot run here (${e.message}), so the video model was tracked without guidance (robust).`;
      } finally {
        guiding = null;
      }
      if (S.video !== video) throw new CancelledError();
    }
    job = new WorkerBridge(newJobWorker);
    showProgress('track', { done: 0, total: S.video.info.frameCount }, 'tracking');
    const out = await job.call<TrackOutput>('track', {
      file: S.video.file, refIndex: S.refIndex, refPoints: S.refPoints, mode, edge: edgeValue(), guide, guideRigid,
    }, guide && guideRigid ? [guide.buffer, guideRigid.buffer] : [], (p) => showProgress('track', p, 'tracking'));
    S.tracks = out;
    showTracksInPreview();
    timeline.series = out;
    const secs = (performance.now() - t0) / 1000;
    const lost = out.states.length - out.decoded;
    const guided = out.mode === 'guided'
      ? ` The face detector guided ${out.guidedFrames} of ${out.states.length - 1} frames${out.guideRejected ? ` (${out.guideRejected} detections too far from the tracked mouth were ignored)` : ''}`
        + (out.headFollowed ? ', and the head\'s motion is taken out.' : '; the head\'s motion could not be measured on the reference frame, so it is not taken out.')
      : '';
    if (lost > 0) say('warning', `Tracked ${out.states.length} frames, but ${lost} could not be decoded and repeat their neighbour's points.${guided}`);
    else if (fallback) say('warning', `Tracked ${out.states.length} frames in ${fmt(secs)} s. ${fallback}`);
    else say('info', `Tracked ${out.states.length} frames in ${fmt(secs)} s.${guided} Scrub the timeline to check the points, then play or download.`);
  } catch (e) {
    if (e instanceof CancelledError) say('info', 'Tracking cancelled.');
    else say('error', `Tracking failed: ${errText(e)}`);
  } finally {
    job?.terminate();
    job = null;
    S.busy = null;
    hideProgress();
    update();
    void seek(S.current, true);
  }
}

// ---------------------------------------------------------------- export

/** Export files kept for a download in progress: deleted this long after the download starts. */
const EXPORT_KEEP_MS = 120_000;
/** The export file being written or downloaded (see export-store.ts); kept out of every sweep. */
const liveExports = new Set<string>();

async function exportVideo(): Promise<void> {
  if (photoDetect.running) await photoDetect.running;
  if (!S.video || !S.photo || !S.tracks || S.busy) return;
  if (!photoEditor.points) return say('warning', 'Place the points on the photo first.');
  if (!S.refPoints) return say('warning', 'Place the points on the reference frame first.');
  player.pause();
  S.busy = 'export';
  update();
  const n = S.video.info.frameCount;
  showProgress('export', { done: 0, total: n }, 'exporting');
  // The last export's file goes now (its download has long started); this one streams to disk.
  for (const old of liveExports) void removeExportFile(old);
  liveExports.clear();
  const outName = exportFileName();
  liveExports.add(outName);
  job = new WorkerBridge(newJobWorker);
  const name = `${baseName(S.photo.name)}-talking.webm`;
  let done = false;
  let stopTracks: (() => void) | null = null;
  try {
    const photo = { rgba: S.photo.rgba.slice(), width: S.photo.width, height: S.photo.height };
    // The tracks stay here: the worker asks for them chunk by chunk (track-feed.ts).
    const served = serveTracks(S.tracks.points, S.tracks.head);
    stopTracks = served.stop;
    const { tracks } = served;
    const r = await job.call<ExportOutput>('export', {
      file: S.video.file, photo, photoPoints: photoEditor.points.slice(), refPoints: S.refPoints.slice(),
      tracks, edge: edgeValue(), hEdge: hEdgeValue(), outName, info: S.video.info,
    } satisfies ExportArgs, [photo.rgba.buffer, tracks.port], (p) => showProgress('export', p, 'exporting'));
    // A disk-backed File (OPFS) when the worker could stream to disk, else the bytes themselves.
    download(r.file ?? new Blob([r.buffer as ArrayBuffer], { type: 'video/webm' }), name);
    done = true;
    if (r.file) setTimeout(() => {
      if (liveExports.delete(outName)) void removeExportFile(outName);
    }, EXPORT_KEEP_MS);
    const dbg = (window as unknown as { talkfaceDebug?: Record<string, unknown> }).talkfaceDebug;
    if (dbg) {
      dbg.lastExport = { fps: r.fps, frames: r.frames, bytes: r.bytes, sink: r.sink, outName: r.file ? outName : null, stages: r.stages, copyFallback: r.copyFallback };
    }
    const notes = [...r.notes];
    const msg = `Downloaded ${name}: ${r.frames} frames, ${r.codec.toUpperCase()}${r.audio ? ' + Opus' : ', no audio'}, encoded at ${fmt(r.fps)} frames/s (compositing ${fmt(r.composeMsPerFrame)} ms a frame).`;
    say(notes.length ? 'warning' : 'info', notes.length ? `${msg} ${notes.join(' ')}` : msg);
  } catch (e) {
    if (e instanceof CancelledError) say('info', 'Export cancelled.');
    else say('error', `Export failed: ${errText(e)}`);
  } finally {
    job?.terminate();
    job = null;
    stopTracks?.();
    if (!done) {
      // Cancelled or failed: the partial file goes (the terminated worker may hold it a moment).
      liveExports.delete(outName);
      void removeExportFile(outName);
    }
    S.busy = null;
    hideProgress();
    update();
  }
}

function tracksJson(): void {
  if (!S.tracks || !S.video || !S.model) return;
  const t = S.tracks;
  const n = t.states.length;
  const r2 = (v: number) => Math.round(v * 100) / 100;
  const perFrame = (xy: Float32Array): number[][][] => {
    const frames: number[][][] = [];
    for (let i = 0; i < n; i++) {
      const f: number[][] = [];
      for (let k = 0; k < 26; k++) f.push([r2(xy[i * 52 + 2 * k]), r2(xy[i * 52 + 2 * k + 1])]);
      frames.push(f);
    }
    return frames;
  };
  const r5 = (v: number) => Math.round(v * 1e5) / 1e5;
  const head: number[][] = [];
  for (let i = 0; i < n; i++) head.push(Array.from(t.head.subarray(i * 4, i * 4 + 4), r5));
  const doc = {
    points: S.model.names,
    fps: S.video.info.fps,
    width: S.video.info.width,
    height: S.video.info.height,
    referenceFrame: S.refIndex,
    mode: t.mode,
    frames: perFrame(t.points),
    head,
    states: Array.from(t.states, (s) => (s === 1 ? 'closing' : 'opening')),
    closedShapes: Array.from(t.closed),
    mw0: Array.from(t.mw0, r2),
    mh0: Array.from(t.mh0, r2),
  };
  download(new Blob([JSON.stringify(doc)], { type: 'application/json' }), `${baseName(S.video.name)}.tracks.json`);
}

// ---------------------------------------------------------------- playback

interface PlayFrame extends FrameReply {
  gen: number;
}

class Player {
  playing = false;
  private gen = 0;
  private from = 0;
  private t0 = 0; // clock time at which frame `from` is due
  private ctx: AudioContext | null = null;
  private src: AudioBufferSourceNode | null = null;
  private queue: PlayFrame[] = [];
  private raf = 0;
  private lastShown = -1;

  private now(): number {
    return this.ctx && this.src ? this.ctx.currentTime : performance.now() / 1000;
  }

  toggle(): void {
    if (this.playing) this.pause();
    else this.play();
  }

  play(): void {
    if (!S.video || !media || this.playing) return;
    const n = S.video.info.frameCount;
    let from = S.current;
    if (from >= n - 1) from = 0;
    this.start(from);
  }

  private start(from: number): void {
    if (!S.video || !media) return;
    this.stopAudio();
    this.playing = true;
    this.from = from;
    this.queue = [];
    this.lastShown = -1;
    this.gen++;
    const gen = this.gen;
    const ts = S.video.info.timestamps;
    media.call('play', { from, gen }).catch(() => undefined);
    if (S.audio) {
      this.ctx ??= new AudioContext();
      void this.ctx.resume();
      const src = this.ctx.createBufferSource();
      src.buffer = S.audio;
      src.connect(this.ctx.destination);
      const at = this.ctx.currentTime + 0.08;
      const offset = ts[from] - S.audioStart;
      if (offset >= 0) src.start(at, offset);
      else src.start(at - offset);
      this.src = src;
      this.t0 = at;
    } else {
      this.t0 = performance.now() / 1000 + 0.08;
    }
    setPlayLabel(true);
    const tick = () => {
      if (!this.playing || gen !== this.gen || !S.video) return;
      const elapsed = this.now() - this.t0;
      const due = frameAt(ts, ts[this.from] + Math.max(0, elapsed));
      media?.send('clock', { index: due });
      while (this.queue.length > 1 && this.queue[1].index <= due) {
        const old = this.queue.shift()!;
        old.frame.close();
        old.result?.close();
      }
      const f = this.queue[0];
      if (f && f.index <= due && f.index !== this.lastShown) {
        this.queue.shift();
        this.lastShown = f.index;
        S.current = f.index;
        showFrame(f);
        updateFrameUi();
      }
      const endT = ts[ts.length - 1] + 1 / S.video.info.fps;
      if (ts[this.from] + elapsed >= endT) {
        if ($<HTMLInputElement>('loop-toggle').checked) {
          this.start(0);
          return;
        }
        this.pause();
        return;
      }
      this.raf = requestAnimationFrame(tick);
    };
    this.raf = requestAnimationFrame(tick);
  }

  onFrame(f: PlayFrame): void {
    if (!this.playing || f.gen !== this.gen) {
      f.frame.close();
      f.result?.close();
      return;
    }
    this.queue.push(f);
  }

  private stopAudio(): void {
    try {
      this.src?.stop();
    } catch {
      /* not started */
    }
    this.src?.disconnect();
    this.src = null;
  }

  pause(): void {
    if (!this.playing) return;
    this.playing = false;
    this.gen++;
    cancelAnimationFrame(this.raf);
    media?.send('stop');
    this.stopAudio();
    for (const f of this.queue) {
      f.frame.close();
      f.result?.close();
    }
    this.queue = [];
    setPlayLabel(false);
    void seek(S.current, true);
  }
}

function frameAt(ts: number[], t: number): number {
  let lo = 0;
  let hi = ts.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (ts[mid] <= t + 1e-6) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

const player = new Player();

function setPlayLabel(playing: boolean): void {
  const b = $('play-button');
  b.innerHTML = playing
    ? '<svg class="ic" viewBox="0 0 16 16" aria-hidden="true"><path d="M3.5 2.5h3v11h-3zM9.5 2.5h3v11h-3z"/></svg><span>Pause</span>'
    : '<svg class="ic" viewBox="0 0 16 16" aria-hidden="true"><path d="M4 2.5v11l9-5.5z"/></svg><span>Play</span>';
  b.setAttribute('aria-pressed', String(playing));
}

// ---------------------------------------------------------------- timeline

const timeline = new Timeline($<HTMLCanvasElement>('chart'), (f) => {
  if (player.playing) player.pause();
  void seek(f);
});

// ---------------------------------------------------------------- misc helpers

function modeValue(): TrackMode {
  return $<HTMLSelectElement>('mode-select').value as TrackMode;
}
function edgeValue(): number {
  const v = Number($<HTMLInputElement>('edge-input').value);
  return Number.isFinite(v) ? Math.max(1, Math.min(255, v)) : 100;
}
function hEdgeValue(): number {
  const v = Number($<HTMLInputElement>('hedge-input').value);
  return Number.isFinite(v) ? Math.max(0, Math.min(20, v)) : 2;
}
function fmt(v: number): string {
  return String(Number(v.toFixed(2)));
}
function baseName(name: string): string {
  return name.replace(/\.[^.]*$/, '').replace(/\.face$/, '').replace(/[^\w.-]+/g, '-') || 'talkface';
}
function errText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}
function download(blob: Blob, name: string): void {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 60_000);
}

function update(): void {
  const has = !!(S.photo && S.video);
  document.body.dataset.state = S.busy === 'track' ? 'tracking' : S.busy === 'export' ? 'exporting'
    : S.video && S.tracks ? 'tracked' : has ? 'ready' : 'empty';
  document.body.classList.toggle('example', S.example);
  $('example-banner').hidden = !S.example;
  const busy = !!S.busy;
  $<HTMLButtonElement>('track-button').disabled = busy || !S.video;
  $<HTMLButtonElement>('export-button').disabled = busy || !S.tracks || !S.photo;
  $<HTMLButtonElement>('tracks-button').disabled = !S.tracks;
  $<HTMLButtonElement>('play-button').disabled = !S.video || S.busy === 'export';
  $<HTMLButtonElement>('prev-button').disabled = !S.video;
  $<HTMLButtonElement>('next-button').disabled = !S.video;
  $<HTMLButtonElement>('record-button').disabled = busy;
  for (const id of ['photo-box-button', 'photo-sym-button', 'photo-save', 'photo-undo', 'photo-redo']) $<HTMLButtonElement>(id).disabled = !S.photo;
  $<HTMLButtonElement>('photo-detect-button').disabled = !S.photo || !!photoDetect.running || S.busy === 'export';
  $<HTMLButtonElement>('frame-detect-button').disabled = !S.video || !!frameDetect.running || !!S.busy;
  for (const id of ['frame-box-button', 'frame-sym-button', 'frame-save', 'frame-undo', 'frame-redo']) {
    $<HTMLButtonElement>(id).disabled = !S.video || S.busy === 'track';
  }
  if (frameEditor) frameEditor.setEditable(S.current === S.refIndex && S.busy !== 'track');
  updateFrameUi();
}

// ---------------------------------------------------------------- input wiring

/** Runs `fn` once the engine is up and any example load has stopped (user input wins over the example). */
function afterExample(fn: () => void): void {
  exampleToken++;
  if (S.example && S.busy) stopJob();
  void Promise.all([engineReady, exampleLoading]).then(fn);
}

function routeFile(file: File, hint?: 'photo' | 'video' | 'photo-points' | 'frame-points'): void {
  if (!S.model || exampleRunning) {
    afterExample(() => routeFile(file, hint));
    return;
  }
  exampleToken++;
  const isJson = /\.json$/i.test(file.name) || file.type === 'application/json';
  if (isJson) {
    void loadPointsFile(hint === 'frame-points' || hint === 'video' ? 'frame' : hint === 'photo' || hint === 'photo-points' ? 'photo' : S.photo && !photoEditor.points ? 'photo' : 'frame', file);
    return;
  }
  const looksVideo = file.type.startsWith('video/') || /\.(mp4|m4v|webm|mkv|mov)$/i.test(file.name);
  const looksImage = file.type.startsWith('image/') || /\.(jpe?g|png|webp|gif|bmp|avif)$/i.test(file.name);
  if (hint === 'photo' || (!hint && looksImage)) void loadPhotoFile(file, file.name).then((ok) => ok && leaveExample());
  else if (hint === 'video' || (!hint && looksVideo)) void loadVideoFile(file, file.name).then((ok) => ok && leaveExample());
  else say('error', `“${file.name}” is neither a photo (JPEG, PNG, WebP) nor a video model (MP4, WebM).`);
}

function leaveExample(): void {
  if (S.example) {
    S.example = false;
    update();
  }
}

function wireInputs(): void {
  const fileInput = (id: string, kind: 'photo' | 'video' | 'photo-points' | 'frame-points') => {
    const el = $<HTMLInputElement>(id);
    el.addEventListener('change', () => {
      const f = el.files?.[0];
      el.value = '';
      if (f) routeFile(f, kind);
    });
  };
  // The detector (about 10 MB, once) loads while the user picks or drags a file.
  for (const id of ['photo-input', 'video-input']) $(id).addEventListener('click', warmDetector, { once: true });
  window.addEventListener('dragenter', warmDetector, { once: true });
  fileInput('photo-input', 'photo');
  fileInput('video-input', 'video');
  fileInput('photo-points-input', 'photo-points');
  fileInput('video-points-input', 'frame-points');

  const zones: [HTMLElement, 'photo' | 'video'][] = [
    [$('photo-drop'), 'photo'], [$('photo-panel'), 'photo'], [$('video-drop'), 'video'], [$('frame-panel'), 'video'],
  ];
  for (const [el, kind] of zones) {
    el.addEventListener('dragover', (e) => {
      e.preventDefault();
      el.classList.add('over');
    });
    el.addEventListener('dragleave', () => el.classList.remove('over'));
    el.addEventListener('drop', (e) => {
      e.preventDefault();
      e.stopPropagation();
      el.classList.remove('over');
      const f = e.dataTransfer?.files[0];
      if (f) routeFile(f, kind);
    });
  }
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    const f = e.dataTransfer?.files[0];
    if (f) routeFile(f);
  });
  window.addEventListener('paste', (e) => {
    const item = Array.from(e.clipboardData?.items ?? []).find((it) => it.kind === 'file');
    const f = item?.getAsFile();
    if (f) {
      e.preventDefault();
      const named = f.name && f.name !== 'image.png' ? f.name : `pasted.${(f.type.split('/')[1] || 'png').replace('jpeg', 'jpg')}`;
      routeFile(new File([f], named, { type: f.type }), f.type.startsWith('image/') ? 'photo' : undefined);
    }
  });

  $('track-button').addEventListener('click', () => void track());
  $('export-button').addEventListener('click', () => void exportVideo());
  $('tracks-button').addEventListener('click', tracksJson);
  cancelButton.addEventListener('click', () => (guiding ?? job ?? probing)?.terminate());
  $('play-button').addEventListener('click', () => player.toggle());
  $('prev-button').addEventListener('click', () => step(-1));
  $('next-button').addEventListener('click', () => step(1));
  $<HTMLInputElement>('frame-slider').addEventListener('input', (e) => {
    if (player.playing) player.pause();
    void seek(Number((e.target as HTMLInputElement).value));
  });
  $('set-ref-button').addEventListener('click', () => {
    if (!S.video || S.busy) return;
    const i = S.current;
    // Tracked points are this frame's own; without tracks the points come from the old reference
    // frame, so the face is searched on this one (kept when none is found).
    const own = !!S.tracks;
    if (S.tracks) S.refPoints = S.tracks.points.slice(i * 52, i * 52 + 52);
    S.refIndex = i;
    frameEditor.clearHistory();
    resetDetect('frame');
    invalidateTracks();
    applyFramePoints(i);
    pushComposer();
    void checkProblems('frame');
    const order = '(frames after it are tracked forward, before it backward)';
    if (own) {
      say('info', `Frame ${i + 1} is now the reference frame: check its points, then track again ${order}.`);
    } else {
      sayFinding('frame', 'info', `Frame ${i + 1} is now the reference frame ${order}.`);
      void autoPlace('frame', true);
    }
  });
  for (const id of ['edge-input', 'hedge-input']) $(id).addEventListener('change', pushComposer);
  $('mode-select').addEventListener('change', invalidateTracks);
  $('edge-input').addEventListener('change', invalidateTracks);
  $('own-files-button').addEventListener('click', () => afterExample(startOwn));
  $('record-button').addEventListener('click', async () => {
    await new Promise<void>((r) => afterExample(r));
    player.pause();
    openRecorder((blob, name) => void loadVideoFile(blob, name).then((ok) => ok && leaveExample()), (m) => say('error', m));
  });

  window.addEventListener('keydown', (e) => {
    const t = e.target as HTMLElement;
    if (t && (t.tagName === 'INPUT' && (t as HTMLInputElement).type !== 'range' && (t as HTMLInputElement).type !== 'checkbox' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA')) return;
    if (!S.model) return;
    if ((e.ctrlKey || e.metaKey) && (e.key === 'z' || e.key === 'Z' || e.key === 'y')) {
      const ed = activeEditor ?? photoEditor;
      if (!ed) return;
      e.preventDefault();
      if (e.key === 'y' || e.shiftKey) ed.redo();
      else ed.undo();
      return;
    }
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.key === ' ') {
      e.preventDefault();
      if (!e.repeat) player.toggle();
    } else if (e.key === 'ArrowLeft') {
      e.preventDefault();
      step(-1);
    } else if (e.key === 'ArrowRight') {
      e.preventDefault();
      step(1);
    } else if (e.key === 'Escape') {
      // Escape cancels a running job as the Cancel button does, else it leaves the box mode.
      if (!cancelButton.hidden) {
        (guiding ?? job ?? probing)?.terminate();
        return;
      }
      photoEditor?.inBoxMode && photoEditor.startBox();
      frameEditor?.inBoxMode && frameEditor.startBox();
    }
  });
  // Space on a focused button would also "click" it on keyup: the page's shortcut wins.
  window.addEventListener('keyup', (e) => {
    if (e.key === ' ' && (e.target as HTMLElement)?.tagName === 'BUTTON') e.preventDefault();
  });
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = window.setTimeout(() => (S.video ? void seek(S.current, true) : drawResult(null)), 120);
  });
}

/** Terminates the running job and lets its clean-up run. */
async function cancelJob(): Promise<void> {
  stopJob();
  await new Promise((r) => setTimeout(r, 0));
}

function step(d: number): void {
  if (!S.video) return;
  if (player.playing) player.pause();
  void seek(S.current + d);
}

function clearPhoto(): void {
  const old = S.photo;
  S.photo = null;
  resetDetect('photo');
  photoEditor.setPoints(null, false);
  photoEditor.setImage(null, 0, 0);
  photoEditor.clearHistory();
  old?.bitmap.close();
  media?.send('setPhoto', null);
  for (const id of ['photo-name', 'photo-dims', 'photo-problems']) $(id).textContent = '';
  $('photo-stage').classList.remove('has-image');
  drawResult(null);
}

function clearVideo(): void {
  resetDetect('frame');
  player.pause();
  media?.terminate();
  media = null;
  S.video = null;
  S.refPoints = null;
  S.tracks = null;
  showTracksInPreview();
  S.refIndex = 0;
  S.current = 0;
  S.audio = null;
  frameEditor.setPoints(null, false);
  frameEditor.setImage(null, 0, 0);
  frameEditor.clearHistory();
  for (const id of ['video-name', 'frame-dims', 'frame-problems']) $(id).textContent = '';
  $('frame-stage').classList.remove('has-image');
  timeline.frameCount = 0;
  timeline.series = null;
  delete (window as unknown as { talkfaceDebug?: object }).talkfaceDebug;
}

function startOwn(): void {
  exampleToken++;
  if (S.busy) stopJob();
  clearPhoto();
  clearVideo();
  S.example = false;
  say('info', 'Drop a photo of a neutral face and a video model of someone talking (or record one with your webcam).');
  update();
}

// ---------------------------------------------------------------- example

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

/** Bumped by anything the user loads: a still-running example load then stops. */
let exampleToken = 0;
let exampleRunning = false;
let exampleLoading: Promise<void> = Promise.resolve();

async function loadExample(): Promise<void> {
  const token = exampleToken;
  const stale = () => token !== exampleToken;
  const [photo, video] = await Promise.all([
    fetchExample('example/photo.png', 'image'), fetchExample('example/model.webm', 'video'),
  ]);
  if (stale()) return;
  if (!photo || !video) {
    say('info', 'Drop a photo of a neutral face and a video model of someone talking (or record one with your webcam).');
    return;
  }
  const [pp, vp] = await Promise.all([
    fetchExample('example/photo.face.json', 'json'), fetchExample('example/model.face.json', 'json'),
  ]);
  // If the user loads something while the example is still loading, take the example's part back out.
  const undoStale = () => {
    if (S.photo?.name === 'example.png' && S.photo.bitmap === examplePhoto) clearPhoto();
    if (S.video?.file === video) clearVideo();
    update();
  };
  let examplePhoto: ImageBitmap | null = null;
  if (stale() || !(await loadPhotoFile(photo, 'example.png', true))) return;
  examplePhoto = S.photo?.bitmap ?? null;
  if (stale()) return undoStale();
  if (!(await loadVideoFile(video, 'example-model.webm', true))) return;
  if (stale()) return undoStale();
  S.example = true;
  if (pp) await loadPointsFile('photo', new File([pp], 'photo.face.json'));
  if (vp && !stale()) await loadPointsFile('frame', new File([vp], 'model.face.json'));
  if (stale()) {
    S.example = false;
    return undoStale();
  }
  update();
  const intro = 'This is the built-in example: a photo and a synthetic talking video model. Press Play, scrub the timeline, download the WebM — or start with your own files.';
  say('info', intro);
  if (pp && vp && !S.busy) {
    // Robust: the synthetic model tracks in a second that way; guided would first run the face
    // detector on its 218 frames (half a minute on a machine without a GPU).
    await track('robust');
    if (S.example && !stale() && messageEl.dataset.level !== 'error') say('info', intro);
  }
}

// ---------------------------------------------------------------- start

let resolveReady: () => void = () => undefined;
/** Resolves once the point model is loaded and the editors exist. */
const engineReady = new Promise<void>((r) => (resolveReady = r));

async function main(): Promise<void> {
  wireInputs();
  // Export files a closed tab left behind (one still being written is locked and stays).
  void sweepExportFiles(10 * 60_000, liveExports);
  update();
  say('info', 'Loading the engine…');
  try {
    const r = await pointsBridge.call<{ model: PointModelInfo }>('model');
    S.model = r.model;
  } catch (e) {
    say('error', `The engine failed to load: ${errText(e)}`);
    return;
  }
  makeEditors(S.model);
  resolveReady();
  update();
  clearMessage();
  exampleRunning = true;
  exampleLoading = loadExample().finally(() => {
    exampleRunning = false;
  });
  await exampleLoading;
}

void main();
