/**
 * Timeline chart after the thesis's Fig. 3.5: MW0 and MH0 (mouth width and
 * height, §3.2) per frame, and the mouth state as a band (opening / closing).
 * Click or drag to seek.
 */

export interface Series {
  mw0: Float32Array;
  mh0: Float32Array;
  states: Uint8Array;
  closed: Uint8Array;
}

export class Timeline {
  private ctx: CanvasRenderingContext2D;
  frameCount = 0;
  current = 0;
  reference = 0;
  series: Series | null = null;
  private dragging = false;

  constructor(
    readonly canvas: HTMLCanvasElement,
    private onSeek: (frame: number) => void,
  ) {
    const ctx = canvas.getContext('2d');
    if (!ctx) throw new Error('no 2D canvas');
    this.ctx = ctx;
    canvas.style.touchAction = 'none';
    canvas.addEventListener('pointerdown', (e) => {
      if (!this.frameCount) return;
      this.dragging = true;
      canvas.setPointerCapture(e.pointerId);
      this.seekAt(e);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (this.dragging) this.seekAt(e);
    });
    const end = (e: PointerEvent) => {
      this.dragging = false;
      if (canvas.hasPointerCapture(e.pointerId)) canvas.releasePointerCapture(e.pointerId);
    };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    new ResizeObserver(() => this.render()).observe(canvas);
  }

  private seekAt(e: PointerEvent): void {
    const r = this.canvas.getBoundingClientRect();
    const pad = 8;
    const t = (e.clientX - r.left - pad) / Math.max(1, r.width - 2 * pad);
    const f = Math.round(t * (this.frameCount - 1));
    this.onSeek(Math.max(0, Math.min(this.frameCount - 1, f)));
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
    const pad = 8;
    const band = 14;
    const top = 18;
    const bottom = h - band - 10;
    const x = (i: number) => pad + (n > 1 ? (i / (n - 1)) * (w - 2 * pad) : 0);
    const s = this.series;
    c.font = '11px system-ui, sans-serif';
    if (s) {
      // State band.
      for (let i = 0; i < n; i++) {
        c.fillStyle = s.states[i] === 1 ? '#e4572e' : '#29bf12';
        const x0 = x(i - 0.5);
        c.fillRect(Math.max(pad, x0), h - band - 4, Math.max(1, x(i + 0.5) - x0), band);
        if (s.closed[i]) {
          c.fillStyle = '#ffd166';
          c.fillRect(Math.max(pad, x0), h - band - 4, Math.max(1, x(i + 0.5) - x0), 3);
        }
      }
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
        for (let i = 0; i < n; i++) {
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
      let lx = pad;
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
    } else {
      c.fillStyle = '#8a8f98';
      c.fillText('Track the mouth to see MW0, MH0 and the mouth state per frame (thesis Fig. 3.5).', pad, 14);
      c.fillStyle = '#2a2e36';
      c.fillRect(pad, h - band - 4, w - 2 * pad, band);
    }
    // Reference frame marker and cursor.
    c.fillStyle = '#ffd166';
    c.beginPath();
    const rx = x(this.reference);
    c.moveTo(rx - 5, h - 2);
    c.lineTo(rx + 5, h - 2);
    c.lineTo(rx, h - 9);
    c.fill();
    c.strokeStyle = '#fff';
    c.lineWidth = 1;
    c.beginPath();
    c.moveTo(x(this.current) + 0.5, 2);
    c.lineTo(x(this.current) + 0.5, h - 2);
    c.stroke();
  }
}
