/**
 * Points editor on a canvas: a box drawn around the lips places the template
 * (fitted by the engine), points are dragged with mouse, pen or touch (pointer
 * events), wheel or buttons zoom, a magnifier follows the dragged point (the
 * thesis places points "by enlarging the image", §5.1), and symmetry snapping
 * mirrors x of a left/right pair about the mid-line while y stays (§4.2.2).
 */

import type { PointModelInfo } from '../workers/points-protocol';

export type { PointModelInfo };

type Mode = 'edit' | 'box' | 'view';

const GROUP_COLORS: Record<string, string> = {
  OuterUpper: '#ff5a5f',
  OuterLower: '#ff9f1c',
  InnerUpper: '#2ec4b6',
  InnerLower: '#3a86ff',
  Face: '#c77dff',
};

export interface EditorHooks {
  /** The user drew a box (image pixels); return the fitted points. */
  fitBox(x0: number, y0: number, x1: number, y1: number): Promise<Float32Array>;
  /** Points changed by the user (after a drag, box, undo…). */
  changed(points: Float32Array | null): void;
  focus(): void;
  /** Where undo / redo go instead of the editor's own list of points (the frame editor's key frames span frames). */
  history?: EditorHistory;
}

/** An undo history kept outside the editor: `record` is called before each change the user makes. */
export interface EditorHistory {
  record(): void;
  undo(): boolean;
  redo(): boolean;
  clear(): void;
}

export class PointsEditor {
  readonly canvas: HTMLCanvasElement;
  private ctx: CanvasRenderingContext2D;
  private image: CanvasImageSource | null = null;
  imageWidth = 0;
  imageHeight = 0;
  points: Float32Array | null = null;
  private mode: Mode = 'edit';
  private editable = true;
  snap = true;
  private zoom = 1;
  private cx = 0; // image point shown at the centre of the canvas
  private cy = 0;
  private hover = -1;
  private drag: { index: number; axis: number; dx: number; dy: number; moved: boolean } | null = null;
  private pan: { x: number; y: number; cx: number; cy: number } | null = null;
  private box: { x0: number; y0: number; x1: number; y1: number } | null = null;
  private undoStack: (Float32Array | null)[] = [];
  private redoStack: (Float32Array | null)[] = [];
  private partnerOf: number[] = [];
  private isMid: boolean[] = [];
  private pointer = { x: 0, y: 0, inside: false };
  label = '';
  onModeChange: (mode: Mode) => void = () => undefined;

  constructor(
    canvas: HTMLCanvasElement,
    private model: PointModelInfo,
    private hooks: EditorHooks,
  ) {
    this.canvas = canvas;
    const ctx = canvas.getContext('2d');
    if (!ctx) throw new Error('no 2D canvas');
    this.ctx = ctx;
    const idx = new Map(model.names.map((n, i) => [n, i]));
    this.partnerOf = model.names.map(() => -1);
    for (const [l, r] of model.partners) {
      const a = idx.get(l)!;
      const b = idx.get(r)!;
      this.partnerOf[a] = b;
      this.partnerOf[b] = a;
    }
    this.isMid = model.names.map((n) => model.midline.includes(n));
    canvas.style.touchAction = 'none';
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('pointercancel', (e) => this.up(e));
    canvas.addEventListener('pointerleave', () => {
      this.pointer.inside = false;
      if (!this.drag) this.hover = -1;
      this.render();
    });
    canvas.addEventListener('wheel', (e) => this.wheel(e), { passive: false });
    canvas.addEventListener('dblclick', () => this.fit());
    new ResizeObserver(() => this.resize()).observe(canvas);
  }

  // ---- public API ----

  setImage(image: CanvasImageSource | null, width: number, height: number, keepView = false): void {
    const sizeChanged = width !== this.imageWidth || height !== this.imageHeight;
    this.image = image;
    this.imageWidth = width;
    this.imageHeight = height;
    if (sizeChanged || !keepView) {
      this.canvas.parentElement?.style.setProperty('--aspect', width && height ? `${width} / ${height}` : '4 / 3');
      this.fit();
    }
    this.resize();
  }

  /** Replaces the points (undoable when `record`). */
  setPoints(p: Float32Array | null, record = true): void {
    if (record) this.pushUndo();
    this.points = p ? p.slice() : null;
    this.render();
    if (record) this.hooks.changed(this.points);
  }

  setEditable(on: boolean): void {
    this.editable = on;
    if (!on && this.mode === 'box') this.setMode('edit');
    this.render();
  }

  startBox(): void {
    if (!this.image) return;
    this.setMode(this.mode === 'box' ? 'edit' : 'box');
  }

  get inBoxMode(): boolean {
    return this.mode === 'box';
  }

  clearHistory(): void {
    this.hooks.history?.clear();
    this.undoStack = [];
    this.redoStack = [];
  }

  undo(): boolean {
    if (this.hooks.history) return this.hooks.history.undo();
    const prev = this.undoStack.pop();
    if (prev === undefined) return false;
    this.redoStack.push(this.points ? this.points.slice() : null);
    this.points = prev;
    this.render();
    this.hooks.changed(this.points);
    return true;
  }

  redo(): boolean {
    if (this.hooks.history) return this.hooks.history.redo();
    const next = this.redoStack.pop();
    if (next === undefined) return false;
    this.undoStack.push(this.points ? this.points.slice() : null);
    this.points = next;
    this.render();
    this.hooks.changed(this.points);
    return true;
  }

  zoomBy(f: number, sx?: number, sy?: number): void {
    if (!this.image) return;
    if (sx === undefined && this.points) {
      // Buttons zoom onto the mouth.
      let x = 0;
      let y = 0;
      const n = this.points.length / 2;
      for (let i = 0; i < n; i++) {
        x += this.points[2 * i];
        y += this.points[2 * i + 1];
      }
      this.zoom = Math.max(1, Math.min(24, this.zoom * f));
      this.cx = x / n;
      this.cy = y / n;
      this.clampView();
      this.render();
      return;
    }
    const rect = this.canvas.getBoundingClientRect();
    const px = sx ?? rect.width / 2;
    const py = sy ?? rect.height / 2;
    const before = this.toImage(px, py);
    this.zoom = Math.max(1, Math.min(24, this.zoom * f));
    const s = this.scale();
    this.cx = before.x - (px - rect.width / 2) / s;
    this.cy = before.y - (py - rect.height / 2) / s;
    this.clampView();
    this.render();
  }

  fit(): void {
    this.zoom = 1;
    this.cx = this.imageWidth / 2;
    this.cy = this.imageHeight / 2;
    this.render();
  }

  /** Image coordinates → CSS pixels relative to the canvas (used by tests and overlays). */
  toScreen(x: number, y: number): { x: number; y: number } {
    const rect = this.canvas.getBoundingClientRect();
    const s = this.scale();
    return { x: (x - this.cx) * s + rect.width / 2, y: (y - this.cy) * s + rect.height / 2 };
  }

  toImage(sx: number, sy: number): { x: number; y: number } {
    const rect = this.canvas.getBoundingClientRect();
    const s = this.scale();
    return { x: (sx - rect.width / 2) / s + this.cx, y: (sy - rect.height / 2) / s + this.cy };
  }

  // ---- internals ----

  private setMode(m: Mode): void {
    this.mode = m;
    this.canvas.dataset.mode = m;
    this.box = null;
    this.onModeChange(m);
    this.render();
  }

  private pushUndo(): void {
    if (this.hooks.history) return this.hooks.history.record();
    this.undoStack.push(this.points ? this.points.slice() : null);
    if (this.undoStack.length > 200) this.undoStack.shift();
    this.redoStack = [];
  }

  private scale(): number {
    const rect = this.canvas.getBoundingClientRect();
    if (!this.imageWidth || !rect.width) return 1;
    const base = Math.min(rect.width / this.imageWidth, rect.height / this.imageHeight);
    return base * this.zoom;
  }

  private clampView(): void {
    this.cx = Math.max(0, Math.min(this.imageWidth, this.cx));
    this.cy = Math.max(0, Math.min(this.imageHeight, this.cy));
  }

  private resize(): void {
    const rect = this.canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(rect.width * dpr));
    const h = Math.max(1, Math.round(rect.height * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    this.render();
  }

  private local(e: PointerEvent | WheelEvent): { x: number; y: number } {
    const rect = this.canvas.getBoundingClientRect();
    return { x: e.clientX - rect.left, y: e.clientY - rect.top };
  }

  private hit(sx: number, sy: number, coarse: boolean): number {
    if (!this.points) return -1;
    const r = coarse ? 14 : 9;
    let best = -1;
    let bestD = r * r;
    for (let i = 0; i < this.points.length / 2; i++) {
      const p = this.toScreen(this.points[2 * i], this.points[2 * i + 1]);
      const d = (p.x - sx) ** 2 + (p.y - sy) ** 2;
      if (d <= bestD) {
        bestD = d;
        best = i;
      }
    }
    return best;
  }

  private midlineX(p: Float32Array): number {
    // The engine's mid-line, the axis its symmetrize mirrors about (§4.2.2).
    return this.model.midlineWeights.reduce((sum, w, i) => sum + w * p[2 * i], 0);
  }

  private down(e: PointerEvent): void {
    if (!this.image) return;
    this.hooks.focus();
    const l = this.local(e);
    this.canvas.setPointerCapture(e.pointerId);
    if (this.mode === 'box' && this.editable) {
      const p = this.toImage(l.x, l.y);
      this.box = { x0: p.x, y0: p.y, x1: p.x, y1: p.y };
      return;
    }
    const i = this.editable && e.button === 0 ? this.hit(l.x, l.y, e.pointerType !== 'mouse') : -1;
    if (i >= 0 && this.points) {
      const ip = this.toImage(l.x, l.y);
      this.drag = {
        index: i,
        axis: this.midlineX(this.points),
        dx: this.points[2 * i] - ip.x,
        dy: this.points[2 * i + 1] - ip.y,
        moved: false,
      };
      this.hover = i;
      this.render();
      return;
    }
    if (this.zoom > 1) this.pan = { x: l.x, y: l.y, cx: this.cx, cy: this.cy };
  }

  private move(e: PointerEvent): void {
    const l = this.local(e);
    this.pointer = { x: l.x, y: l.y, inside: true };
    if (this.box) {
      const p = this.toImage(l.x, l.y);
      this.box.x1 = p.x;
      this.box.y1 = p.y;
      this.render();
      return;
    }
    if (this.drag && this.points) {
      const d = this.drag;
      if (!d.moved) {
        this.pushUndo();
        d.moved = true;
      }
      const ip = this.toImage(l.x, l.y);
      const x = Math.max(0, Math.min(this.imageWidth, ip.x + d.dx));
      const y = Math.max(0, Math.min(this.imageHeight, ip.y + d.dy));
      const p = this.points;
      const i = d.index;
      p[2 * i + 1] = y;
      if (this.snap && this.isMid[i]) {
        p[2 * i] = d.axis;
      } else {
        p[2 * i] = x;
        const j = this.partnerOf[i];
        if (this.snap && j >= 0) p[2 * j] = 2 * d.axis - x;
      }
      this.render();
      return;
    }
    if (this.pan) {
      const s = this.scale();
      this.cx = this.pan.cx - (l.x - this.pan.x) / s;
      this.cy = this.pan.cy - (l.y - this.pan.y) / s;
      this.clampView();
      this.render();
      return;
    }
    const h = this.hit(l.x, l.y, e.pointerType !== 'mouse');
    if (h !== this.hover) {
      this.hover = h;
      this.canvas.title = h >= 0 ? `point ${this.model.names[h]}` : '';
    }
    this.canvas.style.cursor =
      this.mode === 'box' ? 'crosshair' : h >= 0 && this.editable ? 'grab' : this.zoom > 1 ? 'move' : 'default';
    this.render();
  }

  private async up(e: PointerEvent): Promise<void> {
    if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
    if (this.box) {
      const b = this.box;
      this.box = null;
      const x0 = Math.max(0, Math.min(b.x0, b.x1));
      const x1 = Math.min(this.imageWidth, Math.max(b.x0, b.x1));
      const y0 = Math.max(0, Math.min(b.y0, b.y1));
      const y1 = Math.min(this.imageHeight, Math.max(b.y0, b.y1));
      this.setMode('edit');
      if (x1 - x0 >= 4 && y1 - y0 >= 2) {
        const p = await this.hooks.fitBox(x0, y0, x1, y1);
        this.setPoints(p);
      }
      return;
    }
    if (this.drag) {
      const moved = this.drag.moved;
      this.drag = null;
      this.render();
      if (moved) this.hooks.changed(this.points);
    }
    this.pan = null;
  }

  private wheel(e: WheelEvent): void {
    if (!this.image) return;
    e.preventDefault();
    const l = this.local(e);
    this.zoomBy(Math.exp(-e.deltaY * 0.0015), l.x, l.y);
  }

  render(): void {
    // The view's zoom, for scripts (`data-zoom` on the canvas: 1 = fitted).
    this.canvas.dataset.zoom = String(Number(this.zoom.toFixed(3)));
    const c = this.ctx;
    const dpr = window.devicePixelRatio || 1;
    c.setTransform(1, 0, 0, 1, 0, 0);
    c.clearRect(0, 0, this.canvas.width, this.canvas.height);
    if (!this.image) return;
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    const s = this.scale();
    const o = this.toScreen(0, 0);
    c.imageSmoothingEnabled = s < 3;
    c.drawImage(this.image, o.x, o.y, this.imageWidth * s, this.imageHeight * s);
    if (this.points) this.drawPoints(c, (x, y) => this.toScreen(x, y), 1);
    if (this.box) {
      const a = this.toScreen(this.box.x0, this.box.y0);
      const b = this.toScreen(this.box.x1, this.box.y1);
      c.strokeStyle = '#ffd166';
      c.setLineDash([6, 4]);
      c.lineWidth = 1.5;
      c.strokeRect(a.x, a.y, b.x - a.x, b.y - a.y);
      c.setLineDash([]);
    }
    if (this.drag && this.points) this.drawLoupe(c, this.drag.index);
    if (this.hover >= 0 && this.points && !this.box) {
      const i = this.hover;
      const p = this.toScreen(this.points[2 * i], this.points[2 * i + 1]);
      const text = this.model.names[i];
      c.font = '600 12px system-ui, sans-serif';
      const w = c.measureText(text).width + 10;
      c.fillStyle = 'rgba(17,17,17,.85)';
      c.fillRect(p.x + 8, p.y - 24, w, 18);
      c.fillStyle = '#fff';
      c.fillText(text, p.x + 13, p.y - 11);
    }
  }

  private drawPoints(
    c: CanvasRenderingContext2D,
    at: (x: number, y: number) => { x: number; y: number },
    k: number,
  ): void {
    const p = this.points!;
    const path = (ids: number[], close: boolean, color: string) => {
      c.beginPath();
      ids.forEach((id, n) => {
        const q = at(p[2 * id], p[2 * id + 1]);
        if (n === 0) c.moveTo(q.x, q.y);
        else c.lineTo(q.x, q.y);
      });
      if (close) c.closePath();
      c.strokeStyle = color;
      c.lineWidth = 1.25 * k;
      c.stroke();
    };
    c.globalAlpha = 0.8;
    path([0, 1, 2, 3, 4, 5, 6, 13, 12, 11, 10, 9, 8, 7], true, '#ff7b7f');
    path([14, 15, 16, 17, 18, 21, 20, 19], true, '#5fd4c9');
    c.globalAlpha = 1;
    for (let i = 0; i < p.length / 2; i++) {
      const q = at(p[2 * i], p[2 * i + 1]);
      const active = i === this.hover || i === this.drag?.index;
      c.beginPath();
      c.arc(q.x, q.y, (active ? 5 : 3.2) * k, 0, Math.PI * 2);
      c.fillStyle = GROUP_COLORS[this.model.groups[i]] ?? '#fff';
      c.fill();
      c.lineWidth = 1 * k;
      c.strokeStyle = this.editable ? '#fff' : '#222';
      c.stroke();
    }
  }

  private drawLoupe(c: CanvasRenderingContext2D, i: number): void {
    const p = this.points!;
    const x = p[2 * i];
    const y = p[2 * i + 1];
    const rect = this.canvas.getBoundingClientRect();
    const r = Math.min(70, rect.width / 5);
    const here = this.toScreen(x, y);
    // Keep the loupe away from the finger / cursor: opposite top corner.
    const lx = here.x < rect.width / 2 ? rect.width - r - 8 : r + 8;
    const ly = r + 8;
    const mag = Math.max(4, this.scale() * 3);
    c.save();
    c.beginPath();
    c.arc(lx, ly, r, 0, Math.PI * 2);
    c.clip();
    c.fillStyle = '#000';
    c.fillRect(lx - r, ly - r, 2 * r, 2 * r);
    c.imageSmoothingEnabled = false;
    c.drawImage(this.image!, lx - x * mag, ly - y * mag, this.imageWidth * mag, this.imageHeight * mag);
    this.drawPoints(c, (px, py) => ({ x: lx + (px - x) * mag, y: ly + (py - y) * mag }), 1.4);
    c.strokeStyle = 'rgba(255,255,255,.7)';
    c.beginPath();
    c.moveTo(lx - r, ly);
    c.lineTo(lx + r, ly);
    c.moveTo(lx, ly - r);
    c.lineTo(lx, ly + r);
    c.lineWidth = 0.5;
    c.stroke();
    c.restore();
    c.beginPath();
    c.arc(lx, ly, r, 0, Math.PI * 2);
    c.strokeStyle = '#fff';
    c.lineWidth = 2;
    c.stroke();
  }
}
