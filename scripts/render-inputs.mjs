// Input checks of the headless batch mode (`npm run render`), done before any browser starts, so
// that a bad file gives one clear line at once. Pure Node: no browser, no ffmpeg. The page checks
// the same things again (it is the authority on what it can decode); these catch the common
// mistakes early and say what is wrong in words.

import { openSync, readSync, closeSync, statSync, readFileSync } from 'node:fs';
import { basename } from 'node:path';
import { enginePointModel } from './engine-node.mjs';

/** The engine's 26 point names in its order, or null before the engine is built (then only the page checks the names). */
export const POINT_NAMES = (await enginePointModel())?.names ?? null;

/** A partial point file must hold at least these (points.rs `REQUIRED_FOR_FILL`). */
export const REQUIRED_POINTS = ['8.4', '8.3', '8.1', '8.2'];

/** The largest photo we accept: the talking photo is encoded at the photo's size, and
 * WebCodecs' VP9/VP8 encoders (and memory) give out above 4K. */
export const MAX_PHOTO_SIDE = 4096;
export const MAX_PHOTO_PIXELS = 4096 * 4096;

/** Files larger than this are refused before reading (a photo, a points file). */
const MAX_PHOTO_BYTES = 200 * 1024 * 1024;
const MAX_POINTS_BYTES = 1024 * 1024;

/** A bad input: its message is the one line the CLI prints. */
export class InputError extends Error {
  constructor(message) {
    super(message);
    this.name = 'InputError';
  }
}

function fail(msg) {
  throw new InputError(msg);
}

/** Size of a readable regular file, or an InputError naming what the file is for. */
function checkFile(path, what) {
  let st;
  try {
    st = statSync(path);
  } catch (e) {
    if (e.code === 'ENOENT') fail(`${what} ${path} does not exist`);
    if (e.code === 'EACCES') fail(`${what} ${path} cannot be read (permission denied)`);
    fail(`${what} ${path} cannot be read (${e.code || e.message})`);
  }
  if (st.isDirectory()) fail(`${what} ${path} is a folder, not a file`);
  if (!st.isFile()) fail(`${what} ${path} is not a regular file`);
  if (st.size === 0) fail(`${what} ${path} is empty (0 bytes)`);
  try {
    closeSync(openSync(path, 'r'));
  } catch (e) {
    fail(`${what} ${path} cannot be read (${e.code === 'EACCES' ? 'permission denied' : e.code || e.message})`);
  }
  return st.size;
}

function readHead(path, n) {
  const fd = openSync(path, 'r');
  try {
    const buf = Buffer.alloc(n);
    const got = readSync(fd, buf, 0, n, 0);
    return buf.subarray(0, got);
  } finally {
    closeSync(fd);
  }
}

function readAt(fd, pos, n) {
  const buf = Buffer.alloc(n);
  const got = readSync(fd, buf, 0, n, pos);
  return buf.subarray(0, got);
}

/** True when the bytes look like text (UTF-8 / ASCII without control bytes other than whitespace). */
function looksLikeText(buf) {
  if (buf.length === 0) return false;
  let bad = 0;
  for (const b of buf) {
    if (b === 0) return false;
    if (b < 9 || (b > 13 && b < 32)) bad++;
  }
  return bad === 0;
}

/** Names a few common formats we do not take, for a precise message. */
function otherFormat(buf) {
  const s = buf.subarray(0, 16).toString('latin1');
  if (buf.length >= 8 && buf.readUInt32BE(0) === 0x89504e47) return 'a PNG image';
  if (buf[0] === 0xff && buf[1] === 0xd8 && buf[2] === 0xff) return 'a JPEG image';
  if (s.startsWith('RIFF') && s.slice(8, 12) === 'WEBP') return 'a WebP image';
  if (buf.length >= 4 && buf.readUInt32BE(0) === 0x1a45dfa3) return 'a WebM or Matroska video';
  if (s.startsWith('GIF8')) return 'a GIF image';
  if (s.startsWith('BM')) return 'a BMP image';
  if (s.startsWith('%PDF')) return 'a PDF document';
  if (s.startsWith('PK\x03\x04')) return 'a ZIP archive';
  if (s.startsWith('II*\0') || s.startsWith('MM\0*')) return 'a TIFF image';
  if (s.slice(4, 12) === 'ftypheic' || s.slice(4, 12) === 'ftypheix' || s.slice(4, 12) === 'ftypmif1') return 'a HEIC image';
  if (s.slice(4, 12) === 'ftypavif') return 'an AVIF image';
  if (s.slice(4, 8) === 'ftyp') return 'an MP4 or QuickTime video';
  if (s.startsWith('RIFF') && s.slice(8, 12) === 'AVI ') return 'an AVI video';
  if (s.startsWith('RIFF') && s.slice(8, 12) === 'WAVE') return 'a WAV sound file';
  if (s.startsWith('ID3') || (buf[0] === 0xff && (buf[1] & 0xe0) === 0xe0 && buf[1] !== 0xff)) return 'an MP3 sound file';
  if (s.startsWith('OggS')) return 'an Ogg file';
  if (looksLikeText(buf)) return 'a text file';
  return null;
}

// ---------------------------------------------------------------------------------------------
// Photos

/** The EXIF orientation (1–8) in an APP1 segment's body, or 1. */
function exifOrientation(seg) {
  if (seg.length < 14 || seg.subarray(0, 6).toString('latin1') !== 'Exif\0\0') return 1;
  const t = seg.subarray(6);
  const le = t.subarray(0, 2).toString('latin1') === 'II';
  const u16 = (o) => (le ? t.readUInt16LE(o) : t.readUInt16BE(o));
  const u32 = (o) => (le ? t.readUInt32LE(o) : t.readUInt32BE(o));
  const ifd = u32(4);
  if (ifd + 2 > t.length) return 1;
  const n = u16(ifd);
  for (let i = 0; i < n; i++) {
    const e = ifd + 2 + 12 * i;
    if (e + 12 > t.length) return 1;
    if (u16(e) === 0x0112) {
      const v = u16(e + 8);
      return v >= 1 && v <= 8 ? v : 1;
    }
  }
  return 1;
}

/** Width and height of a JPEG as a browser shows it (its first SOF marker, turned by the EXIF
 * orientation as `createImageBitmap` does), or null. */
function jpegSize(path) {
  const fd = openSync(path, 'r');
  let orientation = 1;
  try {
    let pos = 2;
    for (let guard = 0; guard < 10000; guard++) {
      const h = readAt(fd, pos, 4);
      if (h.length < 2) return null;
      if (h[0] !== 0xff) return null;
      const marker = h[1];
      if (marker === 0xff) { pos += 1; continue; } // fill byte
      if (marker === 0xd8 || marker === 0x01 || (marker >= 0xd0 && marker <= 0xd7)) { pos += 2; continue; }
      if (marker === 0xd9 || marker === 0xda) return null; // end of image / start of scan before any SOF
      if (h.length < 4) return null;
      const len = h.readUInt16BE(2);
      if (len < 2) return null;
      const isSof = marker >= 0xc0 && marker <= 0xcf && marker !== 0xc4 && marker !== 0xc8 && marker !== 0xcc;
      if (marker === 0xe1 && orientation === 1) {
        try {
          orientation = exifOrientation(readAt(fd, pos + 4, Math.min(len - 2, 65533)));
        } catch {
          orientation = 1; // a broken EXIF block: the browser ignores it too
        }
      }
      if (isSof) {
        const s = readAt(fd, pos + 4, 5);
        if (s.length < 5) return null;
        const w = s.readUInt16BE(3);
        const h = s.readUInt16BE(1);
        return orientation >= 5 ? { width: h, height: w } : { width: w, height: h };
      }
      pos += 2 + len;
    }
    return null;
  } finally {
    closeSync(fd);
  }
}

function webpSize(buf) {
  const chunk = buf.subarray(12, 16).toString('latin1');
  if (chunk === 'VP8X' && buf.length >= 30) {
    return { width: 1 + buf.readUIntLE(24, 3), height: 1 + buf.readUIntLE(27, 3) };
  }
  if (chunk === 'VP8 ' && buf.length >= 30 && buf[23] === 0x9d && buf[24] === 0x01 && buf[25] === 0x2a) {
    return { width: buf.readUInt16LE(26) & 0x3fff, height: buf.readUInt16LE(28) & 0x3fff };
  }
  if (chunk === 'VP8L' && buf.length >= 25 && buf[20] === 0x2f) {
    const b = buf.readUInt32LE(21);
    return { width: 1 + (b & 0x3fff), height: 1 + ((b >>> 14) & 0x3fff) };
  }
  return null;
}

/**
 * Checks a photo: exists, is a JPEG, PNG or WebP by its bytes, has a readable size within
 * limits. Returns `{ format, width, height }`.
 */
export function checkPhoto(path) {
  const size = checkFile(path, 'photo');
  if (size > MAX_PHOTO_BYTES) fail(`photo ${path} is ${(size / 1048576).toFixed(0)} MB: too large for a photo`);
  const head = readHead(path, 64);
  let format = null;
  let dims = null;
  if (head.length >= 24 && head.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]))) {
    format = 'PNG';
    if (head.subarray(12, 16).toString('latin1') === 'IHDR') dims = { width: head.readUInt32BE(16), height: head.readUInt32BE(20) };
  } else if (head.length >= 3 && head[0] === 0xff && head[1] === 0xd8 && head[2] === 0xff) {
    format = 'JPEG';
    dims = jpegSize(path);
  } else if (head.length >= 16 && head.subarray(0, 4).toString('latin1') === 'RIFF' && head.subarray(8, 12).toString('latin1') === 'WEBP') {
    format = 'WebP';
    dims = webpSize(head);
  } else {
    const other = otherFormat(head);
    fail(`photo ${path} is not a JPEG, PNG or WebP image${other ? ` (it is ${other})` : ''}`);
  }
  if (!dims || !(dims.width > 0) || !(dims.height > 0)) {
    fail(`photo ${path} is a damaged ${format} file: its size cannot be read`);
  }
  if (dims.width > MAX_PHOTO_SIDE || dims.height > MAX_PHOTO_SIDE || dims.width * dims.height > MAX_PHOTO_PIXELS) {
    fail(`photo ${path} is ${dims.width}×${dims.height}: at most ${MAX_PHOTO_SIDE}×${MAX_PHOTO_SIDE} pixels are supported; scale it down first`);
  }
  return { format, ...dims };
}

// ---------------------------------------------------------------------------------------------
// Videos

const MP4_CONTAINERS = new Set(['moov', 'trak', 'mdia', 'minf', 'stbl', 'edts', 'dinf', 'udta']);
const VIDEO_CODECS_MP4 = { avc1: 'H.264', avc3: 'H.264', hvc1: 'H.265', hev1: 'H.265', vp08: 'VP8', vp09: 'VP9', av01: 'AV1', mp4v: 'MPEG-4 Part 2' };

/** Walks MP4 boxes; returns `{ width, height, hasAudio, videoCodec }` or throws an InputError. */
function mp4Info(path, size) {
  const fd = openSync(path, 'r');
  try {
    const top = [];
    let pos = 0;
    while (pos < size) {
      const h = readAt(fd, pos, 16);
      if (h.length < 8) fail(`video ${path} is truncated or damaged: it ends inside an MP4 box header`);
      let boxSize = h.readUInt32BE(0);
      const type = h.subarray(4, 8).toString('latin1');
      let headerLen = 8;
      if (boxSize === 1) {
        if (h.length < 16) fail(`video ${path} is truncated or damaged: it ends inside an MP4 box header`);
        boxSize = Number(h.readBigUInt64BE(8));
        headerLen = 16;
      } else if (boxSize === 0) {
        boxSize = size - pos;
      }
      if (boxSize < headerLen || !/^[\x20-\x7e]{4}$/.test(type)) {
        fail(`video ${path} is damaged: it has an invalid MP4 box at byte ${pos}`);
      }
      if (pos + boxSize > size) {
        fail(`video ${path} is truncated: its '${type}' box needs ${pos + boxSize} bytes but the file has ${size}`);
      }
      top.push({ type, start: pos + headerLen, end: pos + boxSize });
      pos += boxSize;
    }
    const moov = top.find((b) => b.type === 'moov');
    if (!moov) fail(`video ${path} is truncated or incomplete: it has no 'moov' index`);
    if (moov.end - moov.start > 64 * 1024 * 1024) fail(`video ${path} has an implausibly large 'moov' index`);
    const data = readAt(fd, moov.start, moov.end - moov.start);
    const tracks = [];
    let cur = null;
    const walk = (s, e, depth) => {
      let p = s;
      while (p + 8 <= e) {
        let bs = data.readUInt32BE(p);
        const t = data.subarray(p + 4, p + 8).toString('latin1');
        let hl = 8;
        if (bs === 1 && p + 16 <= e) { bs = Number(data.readBigUInt64BE(p + 8)); hl = 16; }
        if (bs === 0) bs = e - p;
        if (bs < hl || p + bs > e) fail(`video ${path} is damaged: its 'moov' index is broken`);
        const body = p + hl;
        if (t === 'trak' && depth === 0) {
          cur = { handler: null, width: 0, height: 0, codec: null };
          tracks.push(cur);
        }
        if (t === 'tkhd' && cur && bs - hl >= 8) {
          cur.width = data.readUInt32BE(p + bs - 8) / 65536;
          cur.height = data.readUInt32BE(p + bs - 4) / 65536;
        } else if (t === 'hdlr' && cur && bs - hl >= 12) {
          cur.handler = data.subarray(body + 8, body + 12).toString('latin1');
        } else if (t === 'stsd' && cur && bs - hl >= 16) {
          cur.codec = data.subarray(body + 12, body + 16).toString('latin1');
        } else if (MP4_CONTAINERS.has(t)) {
          walk(body, p + bs, depth + 1);
        }
        p += bs;
      }
    };
    walk(0, data.length, 0);
    const video = tracks.find((t) => t.handler === 'vide');
    if (!video) fail(`video ${path} has no video track`);
    return {
      width: Math.round(video.width),
      height: Math.round(video.height),
      hasAudio: tracks.some((t) => t.handler === 'soun'),
      videoCodec: VIDEO_CODECS_MP4[video.codec] || video.codec,
    };
  } finally {
    closeSync(fd);
  }
}

/** An EBML variable-length integer at `p`: `{ len, value, unknown }` or null. */
function vint(buf, p, keepMarker) {
  if (p >= buf.length) return null;
  const first = buf[p];
  let len = 1;
  while (len <= 8 && !(first & (0x80 >> (len - 1)))) len++;
  if (len > 8 || p + len > buf.length) return null;
  let value = keepMarker ? first : first & (0xff >> len);
  let allOnes = value === (0xff >> len);
  for (let i = 1; i < len; i++) {
    value = value * 256 + buf[p + i];
    if (buf[p + i] !== 0xff) allOnes = false;
  }
  return { len, value, unknown: !keepMarker && allOnes };
}

/** Reads WebM/Matroska headers; returns `{ width, height, hasAudio, videoCodec }`. */
function webmInfo(path, size) {
  const buf = readHead(path, Math.min(size, 4 * 1024 * 1024));
  const truncated = () => fail(`video ${path} is truncated or damaged: its WebM headers are incomplete`);
  let p = 0;
  const hdrId = vint(buf, p, true);
  const hdrSize = hdrId && vint(buf, p + hdrId.len, false);
  if (!hdrSize) truncated();
  p += hdrId.len + hdrSize.len + hdrSize.value;
  const segId = vint(buf, p, true);
  const segSize = segId && vint(buf, p + segId.len, false);
  if (!segSize || segId.value !== 0x18538067) truncated();
  const segStart = p + segId.len + segSize.len;
  if (!segSize.unknown && segStart + segSize.value > size) {
    fail(`video ${path} is truncated: its WebM segment needs ${segStart + segSize.value} bytes but the file has ${size}`);
  }
  const tracks = [];
  let sawCluster = false;
  const walk = (s, e, track) => {
    let q = s;
    while (q < e) {
      const id = vint(buf, q, true);
      const sz = id && vint(buf, q + id.len, false);
      if (!sz) return false;
      const body = q + id.len + sz.len;
      if (id.value === 0x1f43b675) { sawCluster = true; return true; } // Cluster: headers are done
      const end = sz.unknown ? e : body + sz.value;
      if (end > buf.length) return false;
      if (id.value === 0x1654ae6b) walk(body, end, null); // Tracks
      else if (id.value === 0xae) { const t = { type: 0, codec: '', width: 0, height: 0 }; tracks.push(t); walk(body, end, t); }
      else if (id.value === 0xe0 && track) walk(body, end, track); // Video
      else if (track && id.value === 0x83) track.type = buf.readUIntBE(body, Math.min(sz.value, 6) || 1);
      else if (track && id.value === 0x86) track.codec = buf.subarray(body, end).toString('latin1');
      else if (track && id.value === 0xb0) track.width = buf.readUIntBE(body, Math.min(sz.value, 6) || 1);
      else if (track && id.value === 0xba) track.height = buf.readUIntBE(body, Math.min(sz.value, 6) || 1);
      q = end;
    }
    return true;
  };
  walk(segStart, segSize.unknown ? buf.length : Math.min(buf.length, segStart + segSize.value), null);
  const video = tracks.find((t) => t.type === 1);
  if (!video) {
    if (!sawCluster && buf.length >= size) truncated();
    fail(`video ${path} has no video track`);
  }
  if (!sawCluster && size <= buf.length) fail(`video ${path} is truncated: it holds no frames`);
  const codec = { V_VP8: 'VP8', V_VP9: 'VP9', V_AV1: 'AV1', 'V_MPEG4/ISO/AVC': 'H.264', 'V_MPEGH/ISO/HEVC': 'H.265' }[video.codec] || video.codec;
  return { width: video.width, height: video.height, hasAudio: tracks.some((t) => t.type === 2), videoCodec: codec };
}

/** Codecs Chromium's WebCodecs decodes (TOOLCHAIN.md: avc1, vp8, vp09, av01). */
const DECODABLE = new Set(['H.264', 'VP8', 'VP9', 'AV1']);

/**
 * Checks a video model: exists, is an MP4 or WebM by its bytes, is not truncated (as far as the
 * container shows), has a video track in a codec the browser decodes. Returns
 * `{ container, width, height, hasAudio, videoCodec }`.
 */
export function checkVideo(path) {
  const size = checkFile(path, 'video');
  const head = readHead(path, 64);
  let info;
  let container;
  if (head.length >= 12 && head.subarray(4, 8).toString('latin1') === 'ftyp') {
    const brand = head.subarray(8, 12).toString('latin1');
    if (['heic', 'heix', 'mif1', 'avif'].includes(brand)) fail(`video ${path} is not a video (it is ${otherFormat(head)})`);
    container = 'MP4';
    info = mp4Info(path, size);
  } else if (head.length >= 4 && head.readUInt32BE(0) === 0x1a45dfa3) {
    container = 'WebM';
    info = webmInfo(path, size);
  } else {
    const other = otherFormat(head);
    fail(`video ${path} is not an MP4 or WebM video${other ? ` (it is ${other})` : ''}`);
  }
  if (!DECODABLE.has(info.videoCodec)) {
    fail(`video ${path} uses the ${info.videoCodec} codec, which the browser cannot decode: use H.264, VP8 or VP9`);
  }
  return { container, ...info };
}

// ---------------------------------------------------------------------------------------------
// Point files

/**
 * Reads and checks a `.face.json` points file (format talkface.face/1). `forWhat` is 'photo' or
 * 'video'; `media` (`{ width, height }` or null) is what the points must fit. Returns
 * `{ width, height, points }`.
 */
export function checkPoints(path, forWhat, media, mediaPath) {
  const what = `${forWhat} points file`;
  const size = checkFile(path, what);
  if (size > MAX_POINTS_BYTES) fail(`${what} ${path} is ${(size / 1024).toFixed(0)} KB: too large for a points file`);
  let doc;
  const text = readFileSync(path, 'utf8');
  try {
    doc = JSON.parse(text);
  } catch (e) {
    fail(`${what} ${path} is not valid JSON (${String(e.message).split('\n')[0]})`);
  }
  if (!doc || typeof doc !== 'object' || Array.isArray(doc)) fail(`${what} ${path} is not a talkface points file (expected a JSON object)`);
  if (doc.format !== 'talkface.face/1') {
    fail(`${what} ${path} is not a talkface points file: "format" is ${JSON.stringify(doc.format ?? null)}, expected "talkface.face/1"`);
  }
  const { width, height, points } = doc;
  if (!Number.isInteger(width) || !Number.isInteger(height) || width <= 0 || height <= 0) {
    fail(`${what} ${path} has no valid "width" and "height" (positive integers)`);
  }
  if (!points || typeof points !== 'object' || Array.isArray(points)) fail(`${what} ${path} has no "points" object`);
  const unknown = POINT_NAMES ? Object.keys(points).filter((k) => !POINT_NAMES.includes(k)) : [];
  if (unknown.length) fail(`${what} ${path} has unknown point name${unknown.length > 1 ? 's' : ''} ${unknown.slice(0, 5).join(', ')}`);
  for (const [k, v] of Object.entries(points)) {
    if (!Array.isArray(v) || v.length !== 2 || !v.every((n) => typeof n === 'number' && Number.isFinite(n))) {
      fail(`${what} ${path}: point ${k} is not an [x, y] pair of numbers`);
    }
  }
  const missing = REQUIRED_POINTS.filter((k) => !(k in points));
  if (missing.length) fail(`${what} ${path} lacks point${missing.length > 1 ? 's' : ''} ${missing.join(', ')} (8.4, 8.3, 8.1 and 8.2 are required)`);
  if (media && media.width > 0 && media.height > 0 && (media.width !== width || media.height !== height)) {
    fail(`${what} ${path} was made for a ${width}×${height} image, but ${forWhat} ${basename(mediaPath)} is ${media.width}×${media.height}`);
  }
  const outside = Object.entries(points).filter(([, [x, y]]) => x < 0 || y < 0 || x > width || y > height).map(([k]) => k);
  if (outside.length) fail(`${what} ${path}: point${outside.length > 1 ? 's' : ''} ${outside.slice(0, 5).join(', ')} lie outside the ${width}×${height} image`);
  return { width, height, points };
}
