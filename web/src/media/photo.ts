/** The photo: read, scaled down when too large, handed to the editor, the preview and automatic placement. */
import { $ } from '../app/dom';
import { editors } from '../app/editors';
import { say } from '../app/messages';
import { cancelJob, jobs, type Photo, setState, state } from '../app/store';
import { update } from '../app/view';
import { autoPlace, resetDetect, sayFinding } from '../detect/placement';
import { drawResult, pushComposer } from './frames';

export const MAX_PHOTO_SIDE = 2048;
export const PHOTO_TYPES = ['image/jpeg', 'image/png', 'image/webp'];

/** `quiet`: the built-in example's own load (no message; no automatic placement, it ships its points). */
export async function loadPhotoFile(file: Blob, name: string, quiet = false): Promise<boolean> {
  if (state.busy && state.example) await cancelJob();
  if (state.busy === 'export') {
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
  const old = state.photo;
  const photo: Photo = {
    bitmap: bmp,
    rgba: new Uint8Array(d.buffer),
    width: bmp.width,
    height: bmp.height,
    name,
    original,
  };
  setState({ photo });
  editors.photo.clearHistory();
  editors.photo.setImage(bmp, bmp.width, bmp.height);
  editors.photo.setPoints(null, false);
  old?.bitmap.close();
  $('photo-stage').classList.add('has-image');
  $('photo-name').textContent = name;
  $('photo-dims').textContent = `${bmp.width}×${bmp.height}`;
  $('photo-problems').textContent = '';
  jobs.media?.send('setPhoto', { rgba: photo.rgba, width: photo.width, height: photo.height });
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

export function clearPhoto(): void {
  const old = state.photo;
  setState({ photo: null });
  resetDetect('photo');
  editors.photo.setPoints(null, false);
  editors.photo.setImage(null, 0, 0);
  editors.photo.clearHistory();
  old?.bitmap.close();
  jobs.media?.send('setPhoto', null);
  for (const id of ['photo-name', 'photo-dims', 'photo-problems']) $(id).textContent = '';
  $('photo-stage').classList.remove('has-image');
  drawResult(null);
}
