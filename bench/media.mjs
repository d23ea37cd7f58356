// Inputs of the bench: the fixture d10 with its photo when ../shared/fixtures is there, else the
// page's built-in example; synthetic 720p video models for the memory runs (ffmpeg: testsrc2
// behind a textured face with a mouth that opens and closes and a head that drifts, sine audio),
// cached under .cache/bench. Nothing here is committed.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { basename, join } from 'node:path';

export function faceFile(width, height, points) {
  return JSON.stringify({ format: 'talkface.face/1', width, height, points });
}

function ffmpeg(args) {
  const r = spawnSync('ffmpeg', ['-v', 'error', '-y', ...args], { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`ffmpeg ${args.join(' ')}: ${r.stderr || r.error}`);
}

/** Links `file` into the media folder under `name` (served by the bench server as /media/name). */
function link(mediaDir, file, name = basename(file)) {
  const dst = join(mediaDir, name);
  rmSync(dst, { force: true });
  symlinkSync(file, dst);
  return name;
}

/**
 * Geometry of the synthetic face for a w × h model: face oval, lips, mouth cavity, and the
 * 4 points a box around the lips gives (8.4, 8.3, 8.1, 8.2) in frame 0.
 */
function geometry(w, h) {
  const even = (v) => 2 * Math.round(v / 2);
  const faceW = even(h * 0.55);
  const faceH = even(h * 0.72);
  const lipW = even(faceW * 0.42);
  const lipH = even(lipW * 0.32);
  const cavW = even(lipW * 0.72);
  const cx = w / 2;
  const cy = h / 2;
  const my = cy + faceH * 0.26;
  const amp = Math.max(1, h * 0.012);
  return { faceW, faceH, lipW, lipH, cavW, cx, cy, my, amp };
}

/** A synthetic talking video model (H.264 + AAC MP4) and its frame-0 points; cached. */
export function syntheticModel(dir, { w, h, seconds, fps = 30 }) {
  mkdirSync(dir, { recursive: true });
  const name = `synthetic-${w}x${h}-${seconds}s-${fps}fps.mp4`;
  const file = join(dir, name);
  const g = geometry(w, h);
  const points = {
    '8.4': [g.cx - g.lipW / 2, g.my], '8.3': [g.cx + g.lipW / 2, g.my],
    '8.1': [g.cx, g.my - g.lipH / 2], '8.2': [g.cx, g.my + g.lipH / 2],
  };
  const pointsFile = join(dir, `${name}.face.json`);
  writeFileSync(pointsFile, faceFile(w, h, points));
  if (existsSync(file)) return { file, name, pointsFile, points, width: w, height: h, frames: Math.round(seconds * fps), seconds };
  const tmp = join(dir, `tmp-${process.pid}`);
  mkdirSync(tmp, { recursive: true });
  const face = join(tmp, 'face.png');
  const lips = join(tmp, 'lips.png');
  const cavity = join(tmp, 'cavity.png');
  const inside = (ax, ay, rx, ry) => `lte(pow((X-(${ax}))/(${rx}),2)+pow((Y-(${ay}))/(${ry}),2),1)`;
  const eye = (fx) => inside(`${fx}*W`, '0.36*H', '0.09*W', '0.04*H');
  const lum = '(196+16*sin(X*0.23)*sin(Y*0.19)+10*sin((X+2*Y)*0.05))';
  const shade = `(1-0.75*(${eye(0.3)}+${eye(0.7)}))*(1-0.3*${inside('0.5*W', '0.6*H', '0.06*W', '0.03*H')})`;
  ffmpeg(['-f', 'lavfi', '-i', `color=c=black@0:s=${g.faceW}x${g.faceH},format=rgba`, '-frames:v', '1', '-vf',
    `geq=r='${lum}*${shade}':g='${lum}*0.78*${shade}':b='${lum}*0.64*${shade}':a='255*${inside('W/2', 'H/2', 'W/2', 'H/2')}',format=rgba`, '-pix_fmt', 'rgba', face]);
  ffmpeg(['-f', 'lavfi', '-i', `color=c=black@0:s=${g.lipW}x${g.lipH},format=rgba`, '-frames:v', '1', '-vf',
    `geq=r='170+14*sin(X*0.4)':g='62+8*sin(Y*0.5)':b='72':a='255*${inside('W/2', 'H/2', 'W/2', 'H/2')}',format=rgba`, '-pix_fmt', 'rgba', lips]);
  ffmpeg(['-f', 'lavfi', '-i', `color=c=black@0:s=${g.cavW}x${g.lipH},format=rgba`, '-frames:v', '1', '-vf',
    `geq=r='48':g='18':b='24':a='255*${inside('W/2', 'H/2', 'W/2', 'H/2')}',format=rgba`, '-pix_fmt', 'rgba', cavity]);
  // Head drift (dx, dy) and the opening (0..1) over time; overlay/scale evaluate them per frame.
  const dx = `${g.amp}*sin(2*PI*t/6)`;
  const dy = `${g.amp / 2}*sin(2*PI*t/4)`;
  const open = 'max(0,sin(2*PI*1.1*t))';
  const graph = [
    `[1:v]format=rgba[face]`,
    `[3:v]scale=w=${g.cavW}:h='2*trunc((2+${g.lipH * 0.55}*${open})/2)':eval=frame[cav]`,
    `[0:v][face]overlay=x='${g.cx - g.faceW / 2}+${dx}':y='${g.cy - g.faceH / 2}+${dy}':eval=frame[a]`,
    `[a][2:v]overlay=x='${g.cx - g.lipW / 2}+${dx}':y='${g.my - g.lipH / 2}+${dy}+${g.lipH * 0.2}*${open}':eval=frame[b]`,
    `[b][cav]overlay=x='${g.cx - g.cavW / 2}+${dx}':y='${g.my}+${dy}-overlay_h/2':eval=frame,format=yuv420p[v]`,
  ].join(';');
  ffmpeg([
    '-f', 'lavfi', '-i', `testsrc2=s=${w}x${h}:r=${fps}:d=${seconds}`,
    '-loop', '1', '-framerate', String(fps), '-i', face,
    '-loop', '1', '-framerate', String(fps), '-i', lips,
    '-loop', '1', '-framerate', String(fps), '-i', cavity,
    '-f', 'lavfi', '-i', `sine=frequency=220:sample_rate=48000:duration=${seconds}`,
    '-filter_complex', graph, '-map', '[v]', '-map', '4:a',
    '-c:v', 'libx264', '-preset', 'veryfast', '-crf', '20', '-g', String(2 * fps), '-c:a', 'aac', '-b:a', '96k',
    '-t', String(seconds), '-movflags', '+faststart', `${file}.part.mp4`,
  ]);
  ffmpeg(['-i', `${file}.part.mp4`, '-c', 'copy', file]);
  rmSync(`${file}.part.mp4`, { force: true });
  rmSync(tmp, { recursive: true, force: true });
  return { file, name, pointsFile, points, width: w, height: h, frames: Math.round(seconds * fps), seconds };
}

/** The first frame of a clip as a PNG (a photo for the synthetic cases). */
export function firstFrame(clip, png) {
  if (!existsSync(png)) ffmpeg(['-i', clip, '-frames:v', '1', png]);
  return png;
}

const names = (pts) => ({ names: Object.keys(pts), xy: Object.values(pts).flat() });

/**
 * The main case: `{ clip, photo }`, each with file, name (in /media), points (named, frame 0 /
 * photo) and their .face.json for the page; `source` says where they come from.
 */
export function mainCase(root, cacheDir, { smoke }) {
  const media = join(cacheDir, 'media');
  mkdirSync(media, { recursive: true });
  const fixtures = process.env.BENCH_FIXTURES || join(root, '..', 'shared', 'fixtures'); // (override: to try the fallback)
  let c;
  if (smoke) {
    const m = syntheticModel(join(cacheDir, 'models'), { w: 320, h: 240, seconds: 1 });
    const photo = firstFrame(m.file, join(cacheDir, 'models', `${m.name}.photo.png`));
    c = {
      source: 'synthetic 320×240, 1 s (smoke)',
      clip: { file: m.file, pointsFile: m.pointsFile, points: m.points, label: m.name },
      photo: { file: photo, pointsFile: m.pointsFile.replace('.face.json', '.photo.face.json'), points: m.points, label: 'its frame 0' },
    };
    writeFileSync(c.photo.pointsFile, faceFile(m.width, m.height, m.points));
  } else if (existsSync(join(fixtures, 'video-models', 'd10.mp4'))) {
    const ref = JSON.parse(readFileSync(join(fixtures, 'reference', 'd10.json'), 'utf8'));
    const pref = JSON.parse(readFileSync(join(fixtures, 'reference', 'woman-frontal.json'), 'utf8'));
    const refPts = Object.fromEntries(ref.points.map((n, i) => [n, ref.frames[0][i]]));
    const clipPoints = join(cacheDir, 'd10.face.json');
    const photoPoints = join(cacheDir, 'woman-frontal.face.json');
    writeFileSync(clipPoints, faceFile(ref.width, ref.height, refPts));
    writeFileSync(photoPoints, faceFile(pref.width, pref.height, pref.points));
    c = {
      source: 'fixtures: d10.mp4 (512², H.264, 448 frames) and woman-frontal.jpg (512²)',
      clip: { file: join(fixtures, 'video-models', 'd10.mp4'), pointsFile: clipPoints, points: refPts, label: 'd10' },
      photo: { file: join(fixtures, 'photos', 'woman-frontal.jpg'), pointsFile: photoPoints, points: pref.points, label: 'woman-frontal 512²' },
    };
  } else {
    const ex = join(root, 'public', 'example');
    const read = (f) => JSON.parse(readFileSync(join(ex, f), 'utf8')).points;
    c = {
      source: 'no ../shared/fixtures: the built-in example (public/example/model.webm, photo.png)',
      clip: { file: join(ex, 'model.webm'), pointsFile: join(ex, 'model.face.json'), points: read('model.face.json'), label: 'example model.webm' },
      photo: { file: join(ex, 'photo.png'), pointsFile: join(ex, 'photo.face.json'), points: read('photo.face.json'), label: 'example photo.png' },
    };
  }
  c.clip.name = link(media, c.clip.file, `clip-${basename(c.clip.file)}`);
  c.photo.name = link(media, c.photo.file, `photo-${basename(c.photo.file)}`);
  c.clip.named = names(c.clip.points);
  c.photo.named = names(c.photo.points);
  return c;
}
