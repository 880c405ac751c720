// Hand-off strip chart: one row per slot coloured by camera state over time, pause/resume ticks, targets in view,
// and a top row with the number of tracked targets (the thesis's Figure 6.2, live).
import type { CameraState, HandoffEvent } from '@roundel/protocol';
import { BACKGROUND, STATE_COLOURS } from './palette.ts';

interface Span {
  state: CameraState;
  fromMs: number;
  toMs: number;
  targets: number;
}

export class Timeline {
  /** Longest visible window, ms; until that much history exists the chart spans what there is (at least 20 s). */
  maxWindowMs = 60_000;
  windowMs = 20_000;
  private firstMs = Infinity;
  private ctx: CanvasRenderingContext2D;
  private spans = new Map<string, Span[]>();
  private events: HandoffEvent[] = [];
  private targetCounts: [number, number][] = [];
  private widthPx = 0;
  private heightPx = 0;
  private dpr = 1;
  /** Hub clock now, ms (from the newest message). */
  nowMs = 0;
  /** What the last draw showed, for tests: rows top to bottom and the events in view. */
  drawn = { rows: [] as string[], events: 0, spans: 0 };

  constructor(readonly canvas: HTMLCanvasElement) {
    const ctx = canvas.getContext('2d', { alpha: false });
    if (!ctx) throw new Error('timeline: this browser has no 2D canvas');
    this.ctx = ctx;
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
  }

  private resize(): void {
    const r = this.canvas.getBoundingClientRect();
    this.dpr = window.devicePixelRatio || 1;
    this.widthPx = Math.max(1, Math.round(r.width));
    this.heightPx = Math.max(1, Math.round(r.height));
    this.canvas.width = Math.round(this.widthPx * this.dpr);
    this.canvas.height = Math.round(this.heightPx * this.dpr);
    this.draw();
  }

  /** A camera's state and target count at hub time `timeMs`. */
  cameraState(slot: string, state: CameraState, targets: number, timeMs: number): void {
    this.firstMs = Math.min(this.firstMs, timeMs);
    let list = this.spans.get(slot);
    if (!list) this.spans.set(slot, (list = []));
    const last = list[list.length - 1];
    if (last && last.state === state && last.targets === targets) {
      last.toMs = timeMs;
      return;
    }
    if (last) last.toMs = timeMs;
    list.push({ state, fromMs: timeMs, toMs: timeMs, targets });
    this.prune(list);
  }

  event(e: HandoffEvent): void {
    this.events.push(e);
    if (this.events.length > 2000) this.events.splice(0, 1000);
  }

  targetCount(n: number, timeMs: number): void {
    const last = this.targetCounts[this.targetCounts.length - 1];
    if (last && last[1] === n && timeMs - last[0] < 1000) return;
    this.targetCounts.push([timeMs, n]);
    if (this.targetCounts.length > 5000) this.targetCounts.splice(0, 2500);
  }

  private prune(list: Span[]): void {
    const cut = this.nowMs - 10 * this.windowMs;
    while (list.length > 1 && list[0].toMs < cut) list.shift();
  }

  draw(): void {
    const ctx = this.ctx,
      W = this.widthPx,
      H = this.heightPx;
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, W, H);
    const left = 64,
      right = W - 8,
      top = 6,
      bottom = H - 18;
    if (Number.isFinite(this.firstMs))
      this.windowMs = Math.min(this.maxWindowMs, Math.max(20_000, Math.ceil((this.nowMs - this.firstMs + 1000) / 10_000) * 10_000));
    const tickMs = this.windowMs <= 20_000 ? 5_000 : 10_000;
    const slots = [...this.spans.keys()].sort();
    const rows = ['targets', ...slots];
    const rowH = Math.max(10, (bottom - top) / Math.max(rows.length, 1));
    const t1 = this.nowMs,
      t0 = t1 - this.windowMs;
    const X = (t: number) => left + ((t - t0) / this.windowMs) * (right - left);
    ctx.font = '11px system-ui, sans-serif';
    ctx.textBaseline = 'middle';
    // time axis: a tick every 10 s
    ctx.strokeStyle = '#1c252e';
    ctx.fillStyle = '#6b7785';
    ctx.beginPath();
    for (let k = 0; k <= this.windowMs / tickMs; k++) {
      const x = X(t1 - k * tickMs);
      ctx.moveTo(x, top);
      ctx.lineTo(x, bottom);
      ctx.fillText(k === 0 ? 'now' : `−${(k * tickMs) / 1000} s`, x - 12, H - 8);
    }
    ctx.stroke();
    let spansDrawn = 0;
    rows.forEach((row, i) => {
      const y = top + i * rowH;
      ctx.fillStyle = '#e6edf3';
      ctx.fillText(row, 4, y + rowH / 2);
      if (row === 'targets') {
        const max = Math.max(1, ...this.targetCounts.map((c) => c[1]));
        ctx.strokeStyle = '#ffe14d';
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        let prevY = NaN;
        for (const [t, n] of this.targetCounts) {
          if (t < t0 - 60_000) continue;
          const x = Math.max(left, X(t)),
            yy = y + rowH - 2 - (n / max) * (rowH - 6);
          if (Number.isNaN(prevY)) ctx.moveTo(x, yy);
          else {
            ctx.lineTo(x, prevY);
            ctx.lineTo(x, yy);
          }
          prevY = yy;
        }
        if (!Number.isNaN(prevY)) ctx.lineTo(right, prevY);
        ctx.stroke();
        const n = this.targetCounts[this.targetCounts.length - 1]?.[1] ?? 0;
        ctx.fillStyle = '#ffe14d';
        ctx.fillText(String(n), right - 18, y + rowH / 2);
        return;
      }
      const list = this.spans.get(row) ?? [];
      for (let k = 0; k < list.length; k++) {
        const s = list[k];
        const end = k === list.length - 1 ? t1 : list[k + 1].fromMs;
        if (end < t0) continue;
        const xa = Math.max(left, X(s.fromMs)),
          xb = Math.min(right, X(end));
        if (xb <= xa) continue;
        ctx.fillStyle = STATE_COLOURS[s.state];
        ctx.globalAlpha = s.state === 'active' ? 0.85 : 0.45;
        ctx.fillRect(xa, y + 2, xb - xa, rowH - 4);
        ctx.globalAlpha = 1;
        if (s.targets > 0 && xb - xa > 14) {
          ctx.fillStyle = '#0f1419';
          ctx.fillText(String(s.targets), xa + 3, y + rowH / 2);
        }
        spansDrawn++;
      }
    });
    // events: pause ▼ / resume ▲ on the camera's row; lost / recovered on the targets row
    let evDrawn = 0;
    for (const e of this.events) {
      if (e.timeMs < t0 || e.timeMs > t1 + 1000) continue;
      const rowIdx = e.kind === 'lost' || e.kind === 'recovered' ? 0 : rows.indexOf(e.camera);
      if (rowIdx < 0) continue;
      const x = X(e.timeMs),
        y = top + rowIdx * rowH;
      const colour =
        e.kind === 'pause'
          ? '#ffffff'
          : e.kind === 'resume'
            ? '#2ecc71'
            : e.kind === 'lost'
              ? '#e74c3c'
              : e.kind === 'recovered'
                ? '#2ecc71'
                : '#8a96a3';
      ctx.fillStyle = colour;
      ctx.strokeStyle = colour;
      ctx.beginPath();
      if (e.kind === 'pause' || e.kind === 'lost') {
        ctx.moveTo(x - 4, y);
        ctx.lineTo(x + 4, y);
        ctx.lineTo(x, y + 6);
      } else if (e.kind === 'resume' || e.kind === 'recovered') {
        ctx.moveTo(x - 4, y + rowH);
        ctx.lineTo(x + 4, y + rowH);
        ctx.lineTo(x, y + rowH - 6);
      } else {
        ctx.rect(x - 1, y, 2, rowH);
      }
      ctx.fill();
      evDrawn++;
    }
    ctx.textBaseline = 'alphabetic';
    this.drawn = { rows, events: evDrawn, spans: spansDrawn };
  }
}
