/** The editors' points as files and checks: `.face.json` load and save (facefile.ts), the engine's list of problems under each image. */
import { $, baseName, download, errText } from '../app/dom';
import { editors } from '../app/editors';
import { say } from '../app/messages';
import { state } from '../app/store';
import { seek } from '../media/frames';
import { pointsBridge } from '../workers/spawn';
import { faceFileText, orderPoints, parseFaceFile } from './facefile';

export async function checkProblems(which: 'photo' | 'frame'): Promise<void> {
  const ed = which === 'photo' ? editors.photo : editors.frame;
  const list = $(`${which}-problems`);
  list.textContent = '';
  if (!ed.points || !ed.imageWidth) return;
  if (which === 'frame' && state.current !== state.refIndex) return;
  let text = '';
  try {
    text = await pointsBridge.call('problems', { xy: ed.points, width: ed.imageWidth, height: ed.imageHeight });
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

export function savePoints(which: 'photo' | 'frame'): void {
  const ed = which === 'photo' ? editors.photo : editors.frame;
  const pts = which === 'photo' ? ed.points : state.refPoints;
  if (!pts || !state.model) return say('warning', 'There are no points to save yet.');
  const base =
    which === 'photo'
      ? baseName(state.photo?.name ?? 'photo')
      : `${baseName(state.video?.name ?? 'video')}-frame${state.refIndex}`;
  const w = which === 'photo' ? state.photo!.width : state.video!.info.width;
  const h = which === 'photo' ? state.photo!.height : state.video!.info.height;
  download(new Blob([faceFileText(pts, state.model.names, w, h)], { type: 'application/json' }), `${base}.face.json`);
}

export async function loadPointsFile(which: 'photo' | 'frame', file: File): Promise<boolean> {
  if (!state.model) return false;
  const isPhoto = which === 'photo';
  if (isPhoto && !state.photo) {
    say('warning', 'Load a photo before its points file.');
    return false;
  }
  if (!isPhoto && !state.video) {
    say('warning', 'Load a video model before its points file.');
    return false;
  }
  try {
    const text = await file.text();
    const w = isPhoto ? state.photo!.width : state.video!.info.width;
    const h = isPhoto ? state.photo!.height : state.video!.info.height;
    const part = parseFaceFile(text, state.model.names, w, h, isPhoto ? state.photo!.original : undefined);
    const pts = part.complete
      ? orderPoints(part, state.model.names)
      : await pointsBridge.call('fill', { names: part.names, xy: part.xy });
    if (isPhoto) {
      editors.photo.setPoints(pts);
    } else {
      if (state.current !== state.refIndex) await seek(state.refIndex);
      editors.frame.setPoints(pts);
    }
    const filled = part.complete
      ? ''
      : ` (${part.names.length} given, the other ${state.model.names.length - part.names.length} filled from the template)`;
    say('info', `Loaded ${isPhoto ? 'photo' : 'reference-frame'} points from ${file.name}${filled}.`);
    return true;
  } catch (e) {
    say('error', `${file.name}: ${errText(e)}`);
    return false;
  }
}
