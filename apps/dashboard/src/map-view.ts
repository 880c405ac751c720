// The live map: world frame (metres, x right, y up on screen), view transform, pan, zoom and camera drag, hit tests,
// frame statistics; the layers it draws are in map-layers.ts. Draws in requestAnimationFrame only when something changed.
import type { CameraState } from '@roundel/protocol';
import {
  HANDLE_RADIUS_PX,
  DROP_RADIUS_PX,
  type MapCamera,
  type MapSlot,
  type Track,
  type MapRegistration,
  type DrawnTarget,
  type FrameStats,
} from './map-types.ts';
import { BACKGROUND } from './palette.ts';
import { drawGrid, drawCameras, drawRegistration, drawTargets, drawScaleBar } from './map-layers.ts';

export class MapView {
  readonly canvas: HTMLCanvasElement;
  readonly ctx: CanvasRenderingContext2D;
  /** World point at the canvas centre and pixels per metre. */
  view = { cx: 0, cy: 0, scale: 120 };
  userMoved = false;
  cameras: MapCamera[] = [];
  slots: MapSlot[] = [];
  tracks = new Map<string, Track>();
  /** Hub time of the newest poses (trails fade relative to it), ms. */
  hubNowMs = 0;
  /** A target older than this is drawn hollow (not seen lately), ms. */
  staleAfterMs = 1000;
  /** Redraw every animation frame (for measurements), not only on change. */
  continuous = false;
  /** A running registration to draw, or null. */
  registration: MapRegistration | null = null;
  drawn = {
    targets: {} as Record<string, DrawnTarget>,
    cameras: {} as Record<string, { state: CameraState; colour: string; centre: [number, number]; corners: [number, number][] }>,
    registration: null as null | {
      overlaps: Record<string, { colour: string; centre: [number, number]; polygon: [number, number][] }>;
      proposed: Record<string, { corners: [number, number][] }>;
    },
  };
  stats: FrameStats = { frames: 0, drawMs: [], intervalsMs: [] };
  private dirty = true;
  private scheduled = false;
  private lastFrameAt = 0;
  /** Canvas size in CSS pixels. */
  widthPx = 0;
  heightPx = 0;
  private dpr = 1;

  constructor(canvas: HTMLCanvasElement) {
    this.canvas = canvas;
    const ctx = canvas.getContext('2d', { alpha: false });
    if (!ctx) throw new Error('map: this browser has no 2D canvas');
    this.ctx = ctx;
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
    this.attachPanZoom();
  }

  worldToScreen(x: number, y: number): [number, number] {
    return [this.widthPx / 2 + (x - this.view.cx) * this.view.scale, this.heightPx / 2 - (y - this.view.cy) * this.view.scale];
  }

  screenToWorld(sx: number, sy: number): [number, number] {
    return [this.view.cx + (sx - this.widthPx / 2) / this.view.scale, this.view.cy - (sy - this.heightPx / 2) / this.view.scale];
  }

  invalidate(): void {
    this.dirty = true;
    if (!this.scheduled) {
      this.scheduled = true;
      requestAnimationFrame((t) => this.frame(t));
    }
  }

  /** Fits every camera footprint and slot in view (unless the user has panned or zoomed, or `force`). */
  fit(force = false): void {
    if (this.userMoved && !force) return;
    if (force) this.userMoved = false;
    const pts: [number, number][] = [...this.cameras.flatMap((c) => c.footprint), ...this.slots.map((s) => s.positionM)];
    for (const t of this.tracks.values()) pts.push([t.pose.position[0], t.pose.position[1]]);
    if (pts.length === 0 || this.widthPx === 0) return;
    let x0 = Infinity,
      x1 = -Infinity,
      y0 = Infinity,
      y1 = -Infinity;
    for (const [x, y] of pts) {
      x0 = Math.min(x0, x);
      x1 = Math.max(x1, x);
      y0 = Math.min(y0, y);
      y1 = Math.max(y1, y);
    }
    const w = Math.max(x1 - x0, 0.5),
      h = Math.max(y1 - y0, 0.5);
    this.view = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, scale: Math.min((this.widthPx - 60) / w, (this.heightPx - 60) / h) };
    this.invalidate();
  }

  private resize(): void {
    const r = this.canvas.getBoundingClientRect();
    this.dpr = window.devicePixelRatio || 1;
    // exact CSS size (often fractional) so screen coordinates match pointer events
    this.widthPx = Math.max(1, r.width);
    this.heightPx = Math.max(1, r.height);
    this.canvas.width = Math.max(1, Math.round(this.widthPx * this.dpr));
    this.canvas.height = Math.max(1, Math.round(this.heightPx * this.dpr));
    this.fit();
    this.invalidate();
  }

  /** Set by the app: a camera's centre handle was dragged onto another slot. */
  onCameraDrop: ((fromSlot: string, toSlot: string) => void) | null = null;
  /** A camera being dragged to another slot: its slot and the pointer, CSS px. */
  cameraDrag: { slot: string; x: number; y: number } | null = null;

  /**
   * Drawn targets within `radiusPx` of the screen point: live ones nearest first, then stale ones (a track the hub
   * renamed, e.g. t1 → m3 once its marker ID was confirmed, lingers at its last position until it is dropped).
   */
  targetsAt(x: number, y: number, radiusPx: number): string[] {
    const near = Object.entries(this.drawn.targets)
      .map(([id, d]) => ({ id, d: Math.hypot(d.x - x, d.y - y), t: d.timeMs }))
      .filter((e) => e.d <= radiusPx);
    const newest = Math.max(...near.map((e) => e.t));
    const stale = (e: { t: number }) => (newest - e.t > this.staleAfterMs ? 1 : 0);
    return near.sort((a, b) => stale(a) - stale(b) || a.d - b.d).map((e) => e.id);
  }

  /** The slot (occupied or empty) whose position is within `radiusPx` of the screen point, nearest first. */
  slotAt(x: number, y: number, radiusPx: number): string | null {
    let best: string | null = null,
      bestD = radiusPx;
    const pts = [...this.slots.map((s) => [s.slot, s.positionM] as const), ...this.cameras.map((c) => [c.slot, c.positionM] as const)];
    for (const [slot, p] of pts) {
      const [sx, sy] = this.worldToScreen(p[0], p[1]);
      const d = Math.hypot(sx - x, sy - y);
      if (d <= bestD) {
        bestD = d;
        best = slot;
      }
    }
    return best;
  }

  private attachPanZoom(): void {
    let drag: { x: number; y: number; cx: number; cy: number } | null = null;
    const local = (e: PointerEvent): [number, number] => {
      const r = this.canvas.getBoundingClientRect();
      return [e.clientX - r.left, e.clientY - r.top];
    };
    this.canvas.addEventListener('pointerdown', (e) => {
      this.canvas.setPointerCapture(e.pointerId);
      // Pressing a camera's centre handle (the dot under its name) drags the camera instead of the view.
      const [x, y] = local(e);
      const hit = this.onCameraDrop
        ? this.cameras.find((c) => {
            const [sx, sy] = this.worldToScreen(c.positionM[0], c.positionM[1]);
            return Math.hypot(sx - x, sy - y) <= HANDLE_RADIUS_PX;
          })
        : undefined;
      if (hit) {
        this.cameraDrag = { slot: hit.slot, x, y };
        this.invalidate();
        return;
      }
      drag = { x: e.clientX, y: e.clientY, cx: this.view.cx, cy: this.view.cy };
    });
    this.canvas.addEventListener('pointermove', (e) => {
      if (this.cameraDrag) {
        const [x, y] = local(e);
        this.cameraDrag = { ...this.cameraDrag, x, y };
        this.invalidate();
        return;
      }
      if (!drag) return;
      this.view.cx = drag.cx - (e.clientX - drag.x) / this.view.scale;
      this.view.cy = drag.cy + (e.clientY - drag.y) / this.view.scale;
      this.userMoved = true;
      this.invalidate();
    });
    const end = () => {
      drag = null;
      if (this.cameraDrag) {
        this.cameraDrag = null;
        this.invalidate();
      }
    };
    this.canvas.addEventListener('pointerup', (e) => {
      const cd = this.cameraDrag;
      if (cd) {
        const [x, y] = local(e);
        const to = this.slotAt(x, y, DROP_RADIUS_PX);
        if (to && to !== cd.slot) this.onCameraDrop?.(cd.slot, to);
      }
      end();
    });
    this.canvas.addEventListener('pointercancel', end);
    this.canvas.addEventListener(
      'wheel',
      (e) => {
        e.preventDefault();
        const r = this.canvas.getBoundingClientRect();
        const sx = e.clientX - r.left,
          sy = e.clientY - r.top;
        const [wx, wy] = this.screenToWorld(sx, sy);
        const k = Math.exp(-e.deltaY * 0.0015);
        this.view.scale = Math.min(5000, Math.max(5, this.view.scale * k));
        // keep the world point under the pointer fixed
        this.view.cx = wx - (sx - this.widthPx / 2) / this.view.scale;
        this.view.cy = wy + (sy - this.heightPx / 2) / this.view.scale;
        this.userMoved = true;
        this.invalidate();
      },
      { passive: false },
    );
  }

  private frame(t: number): void {
    this.scheduled = false;
    if (!this.dirty && !this.continuous) return;
    this.dirty = false;
    const t0 = performance.now();
    this.draw();
    const s = this.stats;
    s.frames++;
    s.drawMs.push(performance.now() - t0);
    if (this.lastFrameAt) s.intervalsMs.push(t - this.lastFrameAt);
    this.lastFrameAt = t;
    if (s.drawMs.length > 2000) {
      s.drawMs.splice(0, 1000);
      s.intervalsMs.splice(0, 1000);
    }
    if (this.continuous) this.invalidate();
  }

  resetStats(): void {
    this.stats = { frames: 0, drawMs: [], intervalsMs: [] };
    this.lastFrameAt = 0;
  }

  private draw(): void {
    const ctx = this.ctx;
    ctx.setTransform(this.canvas.width / this.widthPx, 0, 0, this.canvas.height / this.heightPx, 0, 0);
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, this.widthPx, this.heightPx);
    drawGrid(this);
    drawCameras(this);
    drawRegistration(this);
    drawTargets(this);
    drawScaleBar(this);
    const cd = this.cameraDrag;
    const from = cd && this.cameras.find((c) => c.slot === cd.slot);
    if (cd && from) {
      const [fx, fy] = this.worldToScreen(from.positionM[0], from.positionM[1]);
      const to = this.slotAt(cd.x, cd.y, DROP_RADIUS_PX);
      ctx.strokeStyle = to && to !== cd.slot ? '#79b8ff' : '#8a96a3';
      ctx.setLineDash([6, 4]);
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(fx, fy);
      ctx.lineTo(cd.x, cd.y);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = '#e6edf3';
      ctx.font = '12px system-ui, sans-serif';
      ctx.fillText(to && to !== cd.slot ? `move ${cd.slot} → ${to}` : `drop on a slot to move ${cd.slot}`, cd.x + 10, cd.y - 10);
    }
  }
}
