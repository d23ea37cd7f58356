/** #message (`role="alert"`, `data-level`) and the progress bar with its Cancel button. */
import type { Progress } from '../workers/rpc';
import { $ } from './dom';

export const messageEl = $('message');
export function say(level: 'error' | 'warning' | 'info', text: string): void {
  messageEl.dataset.level = level;
  messageEl.textContent = text;
}
export function clearMessage(): void {
  messageEl.textContent = '';
  messageEl.dataset.level = 'info';
}

const progressEl = $<HTMLProgressElement>('progress');
const progressLabel = $('progress-label');
export const cancelButton = $<HTMLButtonElement>('cancel-button');
export function showProgress(task: string, p: Progress | null, label = ''): void {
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
export function hideProgress(): void {
  progressEl.hidden = true;
  delete progressEl.dataset.task;
  progressEl.value = 0;
  cancelButton.hidden = true;
  progressLabel.textContent = '';
}

/** What a cancelled job leaves in #message; the next job takes it down when it starts. */
const CANCELLED = ['Tracking cancelled.', 'Export cancelled.', 'Reading the video was cancelled.'];

/** Clears #message when it only says that the last job was cancelled. */
export function clearCancelled(): void {
  if (CANCELLED.includes(messageEl.textContent ?? '')) clearMessage();
}
