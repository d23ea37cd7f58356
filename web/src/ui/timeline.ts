/**
 * Timeline chart after the thesis's Fig. 3.5: MW0 and MH0 (mouth width and
 * height, §3.2) per frame, and the mouth state as a band (opening / closing);
 * above it the tracker's confidence as a band, doubtful frames (below the low
 * threshold) marked red. Key frames are markers under the band: drag one to
 * move the key. Click or drag elsewhere to seek.
 */

export interface Series {
  mw0: Float32Array;
  mh0: Float32Array;
  states: Uint8Array;
  closed: Uint8Array;
  /** 0–1 a frame (absent: the tracker gave none). */
  confidence?: Float32Array;
}

export interface TimelineHooks {
  seek(frame: number): void;
  /** A key marker was dragged from frame `from` to `to`. */
  moveKey(from: number, to: number): void;
}

const PAD = 8;
/** Heights of the state band, the confidence band above it, and the key markers' row under them. */
const BAND = 14;
const CONF = 6;
const MARKS = 10;

export class Timeline {
  private ctx: CanvasRenderingContext2D;
  frameCount = 0;
  current = 0;
  reference = 0;
  series: Series | null = null;
  /** Frames of the key frames (the reference frame among them). */
  keys: number[] = [];
  /** Confidence below this marks a frame doubtful (the engine's threshold, set once it loads). */
  low = Number.NaN;
  private dragging = false;
  /** A key marker being dragged: where it was, where it is now. */
  private keyDrag: { from: number; to: number } | null = null;

  constructor(
    readonly canvas: HTMLCanvasElement,
    private hooks: TimelineHooks,
  ) {
    const ctx = canvas.getContext('2d');
    if (!ctx) throw new Error('no 2D canvas');
    this.ctx = ctx;
    canvas.style.touchAction = 'none';
    canvas.addEventListener('pointerdown', (e) => {
      if (!this.frameCount) return;
      canvas.setPointerCapture(e.pointerId);
      const key = this.keyAt(e);
      if (key >= 0) {
        this.keyDrag = { from: key, to: key };
        this.hooks.seek(key);
        return;
      }
      this.dragging = true;
      this.seekAt(e);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (this.keyDrag) {
        this.keyDrag.to = this.frameAt(e);
        this.render();
      } else if (this.dragging) this.seekAt(e);
      else canvas.style.cursor = this.keyAt(e) >= 0 ? 'ew-resize' : 'default';
    });
    const end = (e: PointerEvent) => {
      this.dragging = false;
      const d = this.keyDrag;
      this.keyDrag = null;
      if (canvas.hasPointerCapture(e.pointerId)) canvas.releasePointerCapture(e.pointerId);
      if (d && e.type === 'pointerup' && d.to !== d.from) this.hooks.moveKey(d.from, d.to);
      this.render();
    };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    new ResizeObserver(() => this.render()).observe(canvas);
  }

  private frameAt(e: PointerEvent): number {
    const r = this.canvas.getBoundingClientRect();
    const t = (e.clientX - r.left - PAD) / Math.max(1, r.width - 2 * PAD);
    return Math.max(0, Math.min(this.frameCount - 1, Math.round(t * (this.frameCount - 1))));
  }

  /** The key (not the reference frame) whose marker is under the pointer, or −1. */
  private keyAt(e: PointerEvent): number {
    const r = this.canvas.getBoundingClientRect();
    if (e.clientY - r.top < r.height - MARKS - 2) return -1;
    const n = this.frameCount;
    const x = (i: number) => PAD + (n > 1 ? (i / (n - 1)) * (r.width - 2 * PAD) : 0);
    let best = -1;
    let bestD = 7;
    for (const k of this.keys) {
      const d = Math.abs(x(k) - (e.clientX - r.left));
      if (k !== this.reference && d < bestD) {
        best = k;
        bestD = d;
      }
    }
    return best;
  }

  private seekAt(e: PointerEvent): void {
    this.hooks.seek(this.frameAt(e));
  }

  render(): void {
    const c = this.ctx;
    const r = this.canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, Math.round(r.width * dpr));
    const H = Math.max(1, Math.round(r.height * dpr));
    if (this.canvas.width !== W || this.canvas.height !== H) {
      this.canvas.width = W;
      this.canvas.height = H;
    }
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    const w = r.width;
    const h = r.height;
    c.clearRect(0, 0, w, h);
    c.fillStyle = '#15171c';
    c.fillRect(0, 0, w, h);
    const n = this.frameCount;
    if (!n) return;
    const x = (i: number) => PAD + (n > 1 ? (i / (n - 1)) * (w - 2 * PAD) : 0);
    const bandTop = h - MARKS - BAND - 2;
    const confTop = bandTop - CONF - 2;
    c.font = '11px system-ui, sans-serif';
    const s = this.series;
    if (s) {
      this.drawStates(s, x, bandTop);
      if (s.confidence) this.drawConfidence(s.confidence, x, confTop);
      this.drawCurves(s, x, 18, confTop - 4);
    } else {
      c.fillStyle = '#8a8f98';
      c.fillText('Track the mouth to see MW0, MH0 and the mouth state per frame (thesis Fig. 3.5).', PAD, 14);
      c.fillStyle = '#2a2e36';
      c.fillRect(PAD, bandTop, w - 2 * PAD, BAND);
    }
    this.drawMarkers(x, h);
  }

  private drawStates(s: Series, x: (i: number) => number, top: number): void {
    const c = this.ctx;
    for (let i = 0; i < this.frameCount; i++) {
      const x0 = Math.max(PAD, x(i - 0.5));
      const wd = Math.max(1, x(i + 0.5) - x0);
      c.fillStyle = s.states[i] === 1 ? '#e4572e' : '#29bf12';
      c.fillRect(x0, top, wd, BAND);
      if (s.closed[i]) {
        c.fillStyle = '#ffd166';
        c.fillRect(x0, top, wd, 3);
      }
    }
  }

  /** Confidence as grey levels (bright: sure), doubtful frames red, with a tick above each run. */
  private drawConfidence(conf: Float32Array, x: (i: number) => number, top: number): void {
    const c = this.ctx;
    for (let i = 0; i < this.frameCount; i++) {
      const v = conf[i];
      const x0 = Math.max(PAD, x(i - 0.5));
      const wd = Math.max(1, x(i + 0.5) - x0);
      if (!Number.isFinite(v)) c.fillStyle = '#2a2e36';
      else if (v < this.low) c.fillStyle = '#ff3b5c';
      else c.fillStyle = `hsl(210 15% ${Math.round(30 + 50 * Math.min(1, v))}%)`;
      c.fillRect(x0, top, wd, CONF);
      if (v < this.low && !(conf[i - 1] < this.low)) {
        c.fillStyle = '#ff3b5c';
        c.fillRect(x0, top - 5, Math.max(2, wd), 3);
      }
    }
  }

  private drawCurves(s: Series, x: (i: number) => number, top: number, bottom: number): void {
    const c = this.ctx;
    const plot = (v: Float32Array, color: string): [number, number] => {
      let lo = Infinity;
      let hi = -Infinity;
      for (const a of v) {
        if (a < lo) lo = a;
        if (a > hi) hi = a;
      }
      const range: [number, number] = [lo, hi];
      if (hi - lo < 1e-3) {
        hi += 1;
        lo -= 1;
      }
      c.beginPath();
      for (let i = 0; i < this.frameCount; i++) {
        const y = bottom - ((v[i] - lo) / (hi - lo)) * (bottom - top);
        if (i === 0) c.moveTo(x(i), y);
        else c.lineTo(x(i), y);
      }
      c.strokeStyle = color;
      c.lineWidth = 1.5;
      c.stroke();
      return range;
    };
    // Each curve has its own scale; the legend gives its range in pixels.
    const [wl, wh] = plot(s.mw0, '#4cc9f0');
    const [hl, hh] = plot(s.mh0, '#f72585');
    let lx = PAD;
    const label = (text: string, color: string) => {
      c.fillStyle = color;
      c.fillText(text, lx, 12);
      lx += c.measureText(text).width + 14;
    };
    label(`MW0 width ${wl.toFixed(0)}–${wh.toFixed(0)} px`, '#4cc9f0');
    label(`MH0 height ${hl.toFixed(0)}–${hh.toFixed(0)} px`, '#f72585');
    label('opening', '#29bf12');
    label('closing', '#e4572e');
    label('closed mouth', '#ffd166');
    if (s.confidence) label('doubtful (n / N)', '#ff3b5c');
    if (this.keys.length > 1) label('◆ key (drag)', '#8ecae6');
  }

  /** The reference frame (triangle), the other keys (diamonds; one being dragged at its new place) and the cursor. */
  private drawMarkers(x: (i: number) => number, h: number): void {
    const c = this.ctx;
    const y = h - MARKS / 2 - 1;
    c.fillStyle = '#ffd166';
    c.beginPath();
    const rx = x(this.reference);
    c.moveTo(rx - 5, h - 1);
    c.lineTo(rx + 5, h - 1);
    c.lineTo(rx, h - MARKS);
    c.fill();
    const diamond = (cx: number, fill: string) => {
      c.fillStyle = fill;
      c.beginPath();
      c.moveTo(cx, y - 4.5);
      c.lineTo(cx + 4.5, y);
      c.lineTo(cx, y + 4.5);
      c.lineTo(cx - 4.5, y);
      c.fill();
    };
    for (const k of this.keys) {
      if (k === this.reference) continue;
      diamond(x(k), this.keyDrag?.from === k ? 'rgba(142,202,230,.35)' : '#8ecae6');
    }
    if (this.keyDrag && this.keyDrag.to !== this.keyDrag.from) diamond(x(this.keyDrag.to), '#fff');
    c.strokeStyle = '#fff';
    c.lineWidth = 1;
    c.beginPath();
    c.moveTo(x(this.current) + 0.5, 2);
    c.lineTo(x(this.current) + 0.5, h - 2);
    c.stroke();
  }
}
