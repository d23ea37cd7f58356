/** The tracks download (`<video>.tracks.json`, the format in web/README.md). */
import { baseName, download } from '../app/dom';
import { state } from '../app/store';

export function tracksJson(): void {
  if (!state.tracks || !state.video || !state.model) return;
  const t = state.tracks;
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
    points: state.model.names,
    fps: state.video.info.fps,
    width: state.video.info.width,
    height: state.video.info.height,
    referenceFrame: state.refIndex,
    mode: t.mode,
    frames: perFrame(t.points),
    head,
    states: Array.from(t.states, (s) => (s === 1 ? 'closing' : 'opening')),
    closedShapes: Array.from(t.closed),
    mw0: Array.from(t.mw0, r2),
    mh0: Array.from(t.mh0, r2),
  };
  download(new Blob([JSON.stringify(doc)], { type: 'application/json' }), `${baseName(state.video.name)}.tracks.json`);
}
