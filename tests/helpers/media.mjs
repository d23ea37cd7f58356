// ffmpeg / ffprobe helpers for the browser tests (Debian's ffmpeg).
import { execFileSync, spawnSync } from 'node:child_process';

export function haveFfmpeg() {
  return spawnSync('ffprobe', ['-version']).status === 0 && spawnSync('ffmpeg', ['-version']).status === 0;
}

/** Streams, frame count (decoded) and duration of a media file. */
export function probe(file) {
  const out = execFileSync('ffprobe', [
    '-v', 'error', '-count_frames', '-show_entries',
    'stream=codec_type,codec_name,width,height,nb_read_frames,r_frame_rate,sample_rate:format=duration,format_name',
    '-of', 'json', file,
  ], { encoding: 'utf8' });
  const j = JSON.parse(out);
  const video = j.streams.find((s) => s.codec_type === 'video') ?? null;
  const audio = j.streams.find((s) => s.codec_type === 'audio') ?? null;
  const [num, den] = (video?.r_frame_rate ?? '0/1').split('/').map(Number);
  return {
    format: j.format.format_name,
    duration: Number(j.format.duration),
    video: video && { codec: video.codec_name, width: video.width, height: video.height, frames: Number(video.nb_read_frames), fps: num / den },
    audio: audio && { codec: audio.codec_name, sampleRate: Number(audio.sample_rate) },
  };
}

/** What ffmpeg reports decoding the whole file (empty: every packet decoded cleanly). */
export function decodeErrors(file) {
  const r = spawnSync('ffmpeg', ['-v', 'error', '-xerror', '-i', file, '-f', 'null', '-'], { encoding: 'utf8' });
  return `${r.status === 0 ? '' : `exit ${r.status}: `}${r.stderr.trim()}`;
}

/** Decodes the first `count` frames (or a still image) to raw RGBA. */
export function rgbaFrames(file, width, height, count = 1) {
  const buf = execFileSync('ffmpeg', [
    '-v', 'error', '-i', file, '-frames:v', String(count), '-f', 'rawvideo', '-pix_fmt', 'rgba', '-s', `${width}x${height}`, '-',
  ], { maxBuffer: 1 << 30 });
  const size = width * height * 4;
  const frames = [];
  for (let i = 0; i + size <= buf.length; i += size) frames.push(buf.subarray(i, i + size));
  return frames;
}

/** PSNR (dB) over RGB of two RGBA buffers; `keep(x, y)` limits it to some pixels. */
export function psnr(a, b, width, height, keep = () => true) {
  let se = 0;
  let n = 0;
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      if (!keep(x, y)) continue;
      const i = (y * width + x) * 4;
      for (let c = 0; c < 3; c++) {
        const d = a[i + c] - b[i + c];
        se += d * d;
      }
      n += 3;
    }
  }
  if (!n) return Infinity;
  const mse = se / n;
  return mse === 0 ? Infinity : 10 * Math.log10((255 * 255) / mse);
}

/** Runs a command and returns stdout (throws with stderr on failure). */
export function run(cmd, args) {
  const r = spawnSync(cmd, args, { encoding: 'utf8', maxBuffer: 1 << 26 });
  if (r.status !== 0) throw new Error(`${cmd} ${args.join(' ')} failed: ${r.stderr}`);
  return r.stdout;
}

/** Decodes the frames with the given indices (0-based) to raw RGBA, in index order. */
export function rgbaFramesAt(file, width, height, indices) {
  const sorted = [...new Set(indices)].sort((a, b) => a - b);
  const expr = sorted.map((i) => `eq(n\\,${i})`).join('+');
  const buf = execFileSync('ffmpeg', [
    '-v', 'error', '-i', file, '-vf', `select='${expr}'`, '-vsync', '0', '-f', 'rawvideo', '-pix_fmt', 'rgba', '-s', `${width}x${height}`, '-',
  ], { maxBuffer: 1 << 30 });
  const size = width * height * 4;
  const out = new Map();
  sorted.forEach((idx, k) => {
    if ((k + 1) * size <= buf.length) out.set(idx, buf.subarray(k * size, (k + 1) * size));
  });
  return out;
}
