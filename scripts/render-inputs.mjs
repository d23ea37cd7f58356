// What `npm run render` checks itself before any browser starts: only what the page cannot be
// asked, i.e. that each input file can be handed to it and that the outputs can be written. What
// an input holds (its format, size, truncation, points) is the page's to judge: the CLI hands it
// over and reports the page's own answer (scripts/render.mjs).

import { accessSync, closeSync, constants, existsSync, openSync, statSync } from 'node:fs';
import { dirname, extname, resolve } from 'node:path';

/** A bad input or argument: its message is the one line the CLI prints. */
export class InputError extends Error {
  constructor(message) {
    super(message);
    this.name = 'InputError';
  }
}

function fail(msg) {
  throw new InputError(msg);
}

/** A readable, non-empty regular file, or an InputError naming what the file is for. */
export function checkFile(path, what) {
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
}

function checkWritable(path, what) {
  const dir = dirname(resolve(path));
  if (!existsSync(dir)) fail(`cannot write the ${what} ${path}: the folder ${dir} does not exist`);
  try {
    accessSync(dir, constants.W_OK);
  } catch {
    fail(`cannot write the ${what} ${path}: the folder ${dir} is not writable`);
  }
  if (existsSync(path) && statSync(path).isDirectory()) fail(`cannot write the ${what} ${path}: it is a folder`);
}

/** The files of a parsed command line (scripts/render.mjs `parseArgs`): inputs readable, outputs writable. */
export function checkFiles(o) {
  checkFile(o.photo, 'photo');
  checkFile(o.video, 'video');
  if (o.photoPoints) checkFile(o.photoPoints, 'photo points file');
  if (o.videoPoints) checkFile(o.videoPoints, 'video points file');
  if (o.tracksIn) checkFile(o.tracksIn, 'tracks file');
  if (o.out) {
    checkWritable(o.out, 'output');
    for (const input of [o.photo, o.video, o.photoPoints, o.videoPoints, o.tracksIn]) {
      if (input && resolve(input) === resolve(o.out)) fail(`--out ${o.out} would overwrite an input`);
    }
    if (extname(o.out).toLowerCase() !== '.webm') fail(`--out ${o.out} must end in .webm (the export is a WebM)`);
  }
  if (o.tracks) {
    checkWritable(o.tracks, 'tracks file');
    if (o.tracksIn && resolve(o.tracks) === resolve(o.tracksIn)) fail(`--tracks ${o.tracks} would overwrite --tracks-in`);
  }
}
