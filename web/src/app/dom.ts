/** Small helpers of the page: element lookup, the settings inputs, number and file-name formatting, downloads. */
import type { TrackMode } from '../workers/engine';

export const $ = <T extends HTMLElement = HTMLElement>(id: string): T => {
  const el = document.getElementById(id);
  if (!el) throw new Error(`missing #${id}`);
  return el as T;
};

export function modeValue(): TrackMode {
  return $<HTMLSelectElement>('mode-select').value as TrackMode;
}
export function edgeValue(): number {
  const v = Number($<HTMLInputElement>('edge-input').value);
  return Number.isFinite(v) ? Math.max(1, Math.min(255, v)) : 100;
}
export function hEdgeValue(): number {
  const v = Number($<HTMLInputElement>('hedge-input').value);
  return Number.isFinite(v) ? Math.max(0, Math.min(20, v)) : 2;
}
export function fmt(v: number): string {
  return String(Number(v.toFixed(2)));
}
export function baseName(name: string): string {
  return (
    name
      .replace(/\.[^.]*$/, '')
      .replace(/\.face$/, '')
      .replace(/[^\w.-]+/g, '-') || 'talkface'
  );
}
export function errText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}
export function download(blob: Blob, name: string): void {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 60_000);
}
