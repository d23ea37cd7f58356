// A synthetic photo and a synthetic talking clip, drawn here and encoded by ffmpeg, so the
// browser test has data of its own (no fixtures needed). The "face" is a smooth oval with eyes,
// a nose shadow and lips; in the clip the mouth opens and closes (a sine over time) and a sine
// tone plays.
import { spawn } from 'node:child_process';

function clamp(v) {
  return v < 0 ? 0 : v > 255 ? 255 : v;
}

/**
 * Draws one face into an RGBA buffer. `open` in 0..1 opens the mouth.
 * Returns the buffer and the lips' box (image pixels).
 */
export function drawFace(w, h, { open = 0, skin = [214, 170, 140], bg = [70, 96, 128], shift = 0 } = {}) {
  const px = Buffer.alloc(w * h * 4);
  const fx = w / 2 + shift;
  const fy = h * 0.48;
  const frx = w * 0.3;
  const fry = h * 0.4;
  const mx = fx;
  const my = fy + fry * 0.5;
  const mw = frx * 0.55; // half mouth width
  const lip = Math.max(3, h * 0.018);
  const gap = open * h * 0.07; // inner opening height
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const i = (y * w + x) * 4;
      // background: a soft vertical gradient
      let r = bg[0] + (y / h) * 30;
      let g = bg[1] + (y / h) * 20;
      let b = bg[2] - (y / h) * 20;
      const dx = (x - fx) / frx;
      const dy = (y - fy) / fry;
      const d = dx * dx + dy * dy;
      if (d < 1) {
        const shade = 1 - 0.18 * d;
        r = skin[0] * shade;
        g = skin[1] * shade;
        b = skin[2] * shade;
        // eyes
        for (const ex of [fx - frx * 0.4, fx + frx * 0.4]) {
          const ey = fy - fry * 0.2;
          const e = ((x - ex) / (frx * 0.16)) ** 2 + ((y - ey) / (fry * 0.06)) ** 2;
          if (e < 1) {
            r = 245; g = 245; b = 240;
            const p = ((x - ex) / (frx * 0.06)) ** 2 + ((y - ey) / (fry * 0.06)) ** 2;
            if (p < 1) { r = 60; g = 40; b = 30; }
          }
        }
        // nose shadow
        const n = ((x - fx) / (frx * 0.12)) ** 2 + ((y - (fy + fry * 0.18)) / (fry * 0.05)) ** 2;
        if (n < 1) { r *= 0.85; g *= 0.8; b *= 0.8; }
        // lips: an outer ellipse; the inner mouth opens by `gap`
        const ux = (x - mx) / mw;
        const top = my - gap / 2 - lip * (1.1 - 0.5 * ux * ux);
        const bottom = my + gap / 2 + lip * (1.3 - 0.5 * ux * ux);
        if (Math.abs(ux) < 1) {
          const edge = Math.sqrt(1 - ux * ux);
          const t = my - gap / 2 * edge - lip * edge * 1.1;
          const bo = my + gap / 2 * edge + lip * edge * 1.3;
          if (y >= t && y <= bo) {
            const innerT = my - (gap / 2) * edge;
            const innerB = my + (gap / 2) * edge;
            if (gap > 0.5 && y > innerT && y < innerB) {
              // inside the mouth: dark, with a band of teeth at the top
              const teeth = y < innerT + (innerB - innerT) * 0.3;
              r = teeth ? 230 : 70; g = teeth ? 228 : 25; b = teeth ? 220 : 30;
            } else {
              r = 180; g = 70; b = 80;
            }
          }
          void top; void bottom;
        }
      }
      px[i] = clamp(r);
      px[i + 1] = clamp(g);
      px[i + 2] = clamp(b);
      px[i + 3] = 255;
    }
  }
  return {
    rgba: px,
    lips: { x0: mx - mw, x1: mx + mw, y0: my - lip * 1.1 - gap / 2, y1: my + lip * 1.3 + gap / 2 },
    mouthAndChin: { x0: mx - mw * 1.6, x1: mx + mw * 1.6, y0: my - h * 0.08, y1: Math.min(h, fy + fry + h * 0.04) },
  };
}

function ffmpeg(args, input) {
  return new Promise((resolve, reject) => {
    const p = spawn('ffmpeg', ['-v', 'error', '-y', ...args], { stdio: ['pipe', 'ignore', 'pipe'] });
    let err = '';
    p.stderr.on('data', (d) => (err += d));
    p.on('error', reject);
    p.on('exit', (code) => (code === 0 ? resolve() : reject(new Error(`ffmpeg ${args.join(' ')}: ${err}`))));
    if (input) {
      (async () => {
        for await (const chunk of input) {
          if (!p.stdin.write(chunk)) await new Promise((r) => p.stdin.once('drain', r));
        }
        p.stdin.end();
      })().catch(reject);
    } else {
      p.stdin.end();
    }
  });
}

/** Writes a PNG of a closed-mouth face; returns the drawing's geometry. */
export async function writePhoto(file, w, h, opts = {}) {
  const f = drawFace(w, h, { open: 0, ...opts });
  await ffmpeg(['-f', 'rawvideo', '-pix_fmt', 'rgba', '-s', `${w}x${h}`, '-i', '-', '-frames:v', '1', file], [f.rgba]);
  return f;
}

/**
 * Writes a talking clip: `frames` frames at `fps`, mouth open = max(0, sin) ramps, a 440 Hz tone.
 * `container`: 'mp4' (H.264 + AAC) or 'webm' (VP8 + Opus). `audio: false` for a silent clip.
 */
export async function writeClip(file, { w = 320, h = 320, fps = 30, frames = 60, container = 'mp4', audio = true } = {}) {
  const seconds = frames / fps;
  function* gen() {
    for (let i = 0; i < frames; i++) {
      const open = Math.max(0, Math.sin((i / fps) * Math.PI * 2 * 1.2));
      yield drawFace(w, h, { open, skin: [200, 150, 120], bg: [40, 60, 60] }).rgba;
    }
  }
  const v = container === 'mp4'
    ? ['-c:v', 'libx264', '-preset', 'veryfast', '-crf', '18', '-pix_fmt', 'yuv420p']
    : ['-c:v', 'libvpx', '-b:v', '2M', '-pix_fmt', 'yuv420p'];
  const a = audio ? (container === 'mp4' ? ['-c:a', 'aac', '-b:a', '96k'] : ['-c:a', 'libopus', '-b:a', '64k']) : [];
  const audioIn = audio ? ['-f', 'lavfi', '-i', `sine=frequency=440:sample_rate=48000:duration=${seconds}`] : [];
  await ffmpeg([
    '-f', 'rawvideo', '-pix_fmt', 'rgba', '-s', `${w}x${h}`, '-r', String(fps), '-i', '-',
    ...audioIn, ...v, ...a, '-t', String(seconds), file,
  ], gen());
  const first = drawFace(w, h, { open: 0, skin: [200, 150, 120], bg: [40, 60, 60] });
  return { w, h, fps, frames, seconds, lips: first.lips };
}
