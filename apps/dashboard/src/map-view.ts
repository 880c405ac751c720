// The live map: world frame (metres, x right, y up on screen), camera footprints by state, targets with trails,
// covariance ellipses, velocity and heading arrows, marker ID badges, and a running registration's overlaps and
// proposed outlines. Draws in requestAnimationFrame only when something changed.
import type { CameraState, Pose } from '@roundel/protocol';
import { centroid } from './footprint.ts';
import {
  BACKGROUND, FOOTPRINT_FILL_ALPHA, HEADING_COLOUR, ID_BADGE_FILL, ID_BADGE_TEXT, OVERLAP_FILL_ALPHA, PROPOSED_COLOUR, STATE_COLOURS, TARGET_COLOUR,
  VELOCITY_COLOUR,
} from './palette.ts';
import { headingOf, idLabel, markerIdOf } from './targets.ts';

export interface MapCamera {
  slot: string;
  label: string;
  state: CameraState;
  /** Floor polygon, world metres (corners first when drawn from the four image corners). */
  footprint: [number, number][];
  /** Floor points of the image corners top-left, top-right, bottom-right, bottom-left, world metres. */
  corners: [number, number][];
  /** Camera centre projected on the floor, world metres. */
  positionM: [number, number];
}

export interface MapSlot { slot: string; positionM: [number, number]; empty: boolean }

export interface Track {
  id: string;
  pose: Pose;
  /** Hub-clock time of the last estimate, ms. */
  lastMs: number;
  /** [hub ms, x, y] of recent estimates, oldest first. */
  trail: [number, number, number][];
}

/** Overlap of two cameras while registering: the floor both see, coloured by progress. */
export interface MapOverlap {
  key: string;
  polygon: [number, number][];
  colour: string;
  /** Short progress text drawn at its centre, e.g. "24/40". */
  label: string;
  /** The overlap the guidance points at (outlined). */
  guided: boolean;
}

/** A running registration on the map: overlaps by progress and each camera's proposed outline (dashed until accepted). */
export interface MapRegistration {
  overlaps: MapOverlap[];
  proposed: { slot: string; footprint: [number, number][]; corners: [number, number][] }[];
}

export interface DrawnTarget {
  x: number; y: number; timeMs: number;
  /** Decoded marker ID and its label box (CSS px), when the track has one. */
  markerId?: number;
  idBox?: { x: number; y: number; w: number; h: number; text: string };
  /** Heading (radians about world z) and the arrow tip, CSS px, when the pose has one. */
  yaw?: number;
  headingTip?: [number, number];
  /** Velocity arrow tip, CSS px, when drawn. */
  velocityTip?: [number, number];
}

export interface FrameStats { frames: number; drawMs: number[]; intervalsMs: number[] }

/** Seconds of trail kept behind each target. */
export const TRAIL_S = 3;
/** Covariance ellipses are drawn at this many standard deviations. */
const ELLIPSE_SIGMA = 2;
/** Velocity arrows show where a target will be in this many seconds. */
export const ARROW_S = 1;
/** Heading arrows are this long, CSS px, whatever the speed. */
export const HEADING_PX = 30;
const TARGET_RADIUS_PX = 6;
/** A camera's drag handle: the ring around its centre dot, CSS px; drops snap to a slot within DROP_RADIUS_PX. */
const HANDLE_RADIUS_PX = 9;
const DROP_RADIUS_PX = 60;

export class MapView {
  readonly canvas: HTMLCanvasElement;
  private ctx: CanvasRenderingContext2D;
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
    registration: null as null | { overlaps: Record<string, { colour: string; centre: [number, number]; polygon: [number, number][] }>; proposed: Record<string, { corners: [number, number][] }> },
  };
  stats: FrameStats = { frames: 0, drawMs: [], intervalsMs: [] };
  private dirty = true;
  private scheduled = false;
  private lastFrameAt = 0;
  private widthPx = 0;
  private heightPx = 0;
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
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const [x, y] of pts) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
    const w = Math.max(x1 - x0, 0.5), h = Math.max(y1 - y0, 0.5);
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
    const near = Object.entries(this.drawn.targets).map(([id, d]) => ({ id, d: Math.hypot(d.x - x, d.y - y), t: d.timeMs })).filter((e) => e.d <= radiusPx);
    const newest = Math.max(...near.map((e) => e.t));
    const stale = (e: { t: number }) => (newest - e.t > this.staleAfterMs ? 1 : 0);
    return near.sort((a, b) => stale(a) - stale(b) || a.d - b.d).map((e) => e.id);
  }

  /** The slot (occupied or empty) whose position is within `radiusPx` of the screen point, nearest first. */
  slotAt(x: number, y: number, radiusPx: number): string | null {
    let best: string | null = null, bestD = radiusPx;
    const pts = [...this.slots.map((s) => [s.slot, s.positionM] as const), ...this.cameras.map((c) => [c.slot, c.positionM] as const)];
    for (const [slot, p] of pts) {
      const [sx, sy] = this.worldToScreen(p[0], p[1]);
      const d = Math.hypot(sx - x, sy - y);
      if (d <= bestD) { bestD = d; best = slot; }
    }
    return best;
  }

  private attachPanZoom(): void {
    let drag: { x: number; y: number; cx: number; cy: number } | null = null;
    const local = (e: PointerEvent): [number, number] => { const r = this.canvas.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; };
    this.canvas.addEventListener('pointerdown', (e) => {
      this.canvas.setPointerCapture(e.pointerId);
      // Pressing a camera's centre handle (the dot under its name) drags the camera instead of the view.
      const [x, y] = local(e);
      const hit = this.onCameraDrop ? this.cameras.find((c) => { const [sx, sy] = this.worldToScreen(c.positionM[0], c.positionM[1]); return Math.hypot(sx - x, sy - y) <= HANDLE_RADIUS_PX; }) : undefined;
      if (hit) { this.cameraDrag = { slot: hit.slot, x, y }; this.invalidate(); return; }
      drag = { x: e.clientX, y: e.clientY, cx: this.view.cx, cy: this.view.cy };
    });
    this.canvas.addEventListener('pointermove', (e) => {
      if (this.cameraDrag) { const [x, y] = local(e); this.cameraDrag = { ...this.cameraDrag, x, y }; this.invalidate(); return; }
      if (!drag) return;
      this.view.cx = drag.cx - (e.clientX - drag.x) / this.view.scale;
      this.view.cy = drag.cy + (e.clientY - drag.y) / this.view.scale;
      this.userMoved = true;
      this.invalidate();
    });
    const end = () => { drag = null; if (this.cameraDrag) { this.cameraDrag = null; this.invalidate(); } };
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
    this.canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      const r = this.canvas.getBoundingClientRect();
      const sx = e.clientX - r.left, sy = e.clientY - r.top;
      const [wx, wy] = this.screenToWorld(sx, sy);
      const k = Math.exp(-e.deltaY * 0.0015);
      this.view.scale = Math.min(5000, Math.max(5, this.view.scale * k));
      // keep the world point under the pointer fixed
      this.view.cx = wx - (sx - this.widthPx / 2) / this.view.scale;
      this.view.cy = wy + (sy - this.heightPx / 2) / this.view.scale;
      this.userMoved = true;
      this.invalidate();
    }, { passive: false });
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
    if (s.drawMs.length > 2000) { s.drawMs.splice(0, 1000); s.intervalsMs.splice(0, 1000); }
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
    this.drawGrid();
    this.drawCameras();
    this.drawRegistration();
    this.drawTargets();
    this.drawScaleBar();
    const cd = this.cameraDrag;
    const from = cd && this.cameras.find((c) => c.slot === cd.slot);
    if (cd && from) {
      const [fx, fy] = this.worldToScreen(from.positionM[0], from.positionM[1]);
      const to = this.slotAt(cd.x, cd.y, DROP_RADIUS_PX);
      ctx.strokeStyle = to && to !== cd.slot ? '#79b8ff' : '#8a96a3';
      ctx.setLineDash([6, 4]); ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(fx, fy); ctx.lineTo(cd.x, cd.y); ctx.stroke(); ctx.setLineDash([]);
      ctx.fillStyle = '#e6edf3'; ctx.font = '12px system-ui, sans-serif';
      ctx.fillText(to && to !== cd.slot ? `move ${cd.slot} → ${to}` : `drop on a slot to move ${cd.slot}`, cd.x + 10, cd.y - 10);
    }
  }

  /** Grid step in metres: 1, 2 or 5 × 10^k, about 80 px on screen. */
  private gridStepM(): number {
    const raw = 80 / this.view.scale;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
    return 10 * p;
  }

  private drawGrid(): void {
    const ctx = this.ctx;
    const step = this.gridStepM();
    const [x0, y1] = this.screenToWorld(0, 0);
    const [x1, y0] = this.screenToWorld(this.widthPx, this.heightPx);
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#1c252e';
    ctx.beginPath();
    for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
      const sx = Math.round(this.worldToScreen(x, 0)[0]) + 0.5;
      ctx.moveTo(sx, 0); ctx.lineTo(sx, this.heightPx);
    }
    for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
      const sy = Math.round(this.worldToScreen(0, y)[1]) + 0.5;
      ctx.moveTo(0, sy); ctx.lineTo(this.widthPx, sy);
    }
    ctx.stroke();
    // axes: x red, y green, 1 grid step long arrows from the origin
    const [ox, oy] = this.worldToScreen(0, 0);
    ctx.lineWidth = 2;
    ctx.strokeStyle = '#d9534f';
    ctx.beginPath(); ctx.moveTo(ox, oy); ctx.lineTo(ox + step * this.view.scale, oy); ctx.stroke();
    ctx.strokeStyle = '#5cb85c';
    ctx.beginPath(); ctx.moveTo(ox, oy); ctx.lineTo(ox, oy - step * this.view.scale); ctx.stroke();
    ctx.fillStyle = '#8a96a3';
    ctx.font = '11px system-ui, sans-serif';
    ctx.fillText('x', ox + step * this.view.scale + 4, oy + 4);
    ctx.fillText('y', ox - 3, oy - step * this.view.scale - 6);
  }

  private drawScaleBar(): void {
    const ctx = this.ctx;
    const step = this.gridStepM();
    const px = step * this.view.scale;
    const x = 16, y = this.heightPx - 18;
    ctx.fillStyle = 'rgba(15,20,25,0.8)';
    ctx.fillRect(x - 6, y - 18, px + 60, 28);
    ctx.strokeStyle = '#e6edf3';
    ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(x, y - 5); ctx.lineTo(x, y); ctx.lineTo(x + px, y); ctx.lineTo(x + px, y - 5); ctx.stroke();
    ctx.fillStyle = '#e6edf3';
    ctx.font = '12px system-ui, sans-serif';
    ctx.fillText(step >= 1 ? `${step} m` : `${Math.round(step * 1000)} mm`, x + px + 6, y);
  }

  private drawCameras(): void {
    const ctx = this.ctx;
    const drawn: MapView['drawn']['cameras'] = {};
    ctx.font = '12px system-ui, sans-serif';
    ctx.textAlign = 'center';
    for (const s of this.slots) {
      if (!s.empty) continue;
      const [sx, sy] = this.worldToScreen(s.positionM[0], s.positionM[1]);
      ctx.strokeStyle = '#4a5561';
      ctx.setLineDash([4, 4]);
      ctx.lineWidth = 1;
      ctx.strokeRect(sx - 14, sy - 10, 28, 20);
      ctx.setLineDash([]);
      ctx.fillStyle = '#6b7785';
      ctx.fillText(`${s.slot} (empty)`, sx, sy + 24);
    }
    for (const c of this.cameras) {
      const colour = STATE_COLOURS[c.state];
      const pts = c.footprint.map(([x, y]) => this.worldToScreen(x, y));
      ctx.beginPath();
      pts.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      ctx.closePath();
      ctx.globalAlpha = FOOTPRINT_FILL_ALPHA;
      ctx.fillStyle = colour;
      ctx.fill();
      ctx.globalAlpha = 1;
      ctx.strokeStyle = colour;
      ctx.lineWidth = 2;
      ctx.stroke();
      const centre = this.worldToScreen(c.positionM[0], c.positionM[1]);
      ctx.fillStyle = colour;
      ctx.beginPath(); ctx.arc(centre[0], centre[1], 3, 0, 2 * Math.PI); ctx.fill();
      if (this.onCameraDrop) { ctx.strokeStyle = colour; ctx.lineWidth = 1; ctx.beginPath(); ctx.arc(centre[0], centre[1], HANDLE_RADIUS_PX - 2, 0, 2 * Math.PI); ctx.stroke(); }
      ctx.fillStyle = '#e6edf3';
      ctx.fillText(c.label, centre[0], centre[1] - 8);
      ctx.fillStyle = colour;
      ctx.fillText(c.state, centre[0], centre[1] + 16);
      drawn[c.slot] = { state: c.state, colour, centre, corners: c.corners.map(([x, y]) => this.worldToScreen(x, y)) };
    }
    ctx.textAlign = 'start';
    this.drawn.cameras = drawn;
  }

  private drawRegistration(): void {
    const reg = this.registration;
    if (!reg) { this.drawn.registration = null; return; }
    const ctx = this.ctx;
    const drawn: NonNullable<MapView['drawn']['registration']> = { overlaps: {}, proposed: {} };
    const path = (poly: [number, number][]) => {
      ctx.beginPath();
      poly.forEach(([x, y], i) => { const [sx, sy] = this.worldToScreen(x, y); if (i) ctx.lineTo(sx, sy); else ctx.moveTo(sx, sy); });
      ctx.closePath();
    };
    ctx.font = 'bold 12px system-ui, sans-serif';
    ctx.textAlign = 'center';
    for (const o of reg.overlaps) {
      if (o.polygon.length < 3) continue;
      path(o.polygon);
      ctx.globalAlpha = OVERLAP_FILL_ALPHA;
      ctx.fillStyle = o.colour;
      ctx.fill();
      ctx.globalAlpha = 1;
      if (o.guided) {
        ctx.strokeStyle = '#ffffff';
        ctx.lineWidth = 2;
        ctx.setLineDash([2, 3]);
        ctx.stroke();
        ctx.setLineDash([]);
      }
      const c = centroid(o.polygon);
      const [cx, cy] = this.worldToScreen(c[0], c[1]);
      ctx.fillStyle = 'rgba(15,20,25,0.85)';
      const w = ctx.measureText(o.label).width + 8;
      ctx.fillRect(cx - w / 2, cy - 9, w, 17);
      ctx.fillStyle = o.colour;
      ctx.fillText(o.label, cx, cy + 4);
      drawn.overlaps[o.key] = { colour: o.colour, centre: [cx, cy], polygon: o.polygon.map(([x, y]) => this.worldToScreen(x, y)) };
    }
    ctx.textAlign = 'start';
    ctx.strokeStyle = PROPOSED_COLOUR;
    ctx.lineWidth = 1.5;
    ctx.setLineDash([8, 5]);
    for (const p of reg.proposed) {
      path(p.footprint);
      ctx.stroke();
      drawn.proposed[p.slot] = { corners: p.corners.map(([x, y]) => this.worldToScreen(x, y)) };
    }
    ctx.setLineDash([]);
    this.drawn.registration = drawn;
  }

  private drawTargets(): void {
    const ctx = this.ctx;
    const drawn: Record<string, DrawnTarget> = {};
    const now = this.hubNowMs;
    const s = this.view.scale;
    // trails: a few strokes per target with rising opacity, oldest first
    const BUCKETS = 5;
    ctx.lineWidth = 2;
    ctx.strokeStyle = TARGET_COLOUR;
    for (let b = 0; b < BUCKETS; b++) {
      const from = now - TRAIL_S * 1000 * (1 - b / BUCKETS), to = now - TRAIL_S * 1000 * (1 - (b + 1) / BUCKETS);
      ctx.globalAlpha = 0.1 + 0.5 * (b / (BUCKETS - 1));
      ctx.beginPath();
      for (const t of this.tracks.values()) {
        let started = false;
        for (const p of t.trail) {
          if (p[0] < from - 40) continue;
          if (p[0] > to) break;
          const [x, y] = this.worldToScreen(p[1], p[2]);
          if (started) ctx.lineTo(x, y); else { ctx.moveTo(x, y); started = true; }
        }
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
    for (const t of this.tracks.values()) {
      const p = t.pose.position;
      const [x, y] = this.worldToScreen(p[0], p[1]);
      const stale = now - t.lastMs > this.staleAfterMs;
      const d: DrawnTarget = { x, y, timeMs: t.lastMs };
      // covariance ellipse from the xy block: eigen-decomposition of [[a, b], [b, c]]
      const cv = t.pose.covariance;
      const a = cv[0], b = (cv[1] + cv[3]) / 2, c = cv[4];
      const tr = (a + c) / 2, dd = Math.sqrt(Math.max(0, ((a - c) / 2) ** 2 + b * b));
      const l1 = Math.max(0, tr + dd), l2 = Math.max(0, tr - dd);
      const ang = Math.atan2(l1 - a, b || 1e-300);
      const ra = ELLIPSE_SIGMA * Math.sqrt(l1) * s, rb = ELLIPSE_SIGMA * Math.sqrt(l2) * s;
      if (ra > 1) {
        ctx.strokeStyle = 'rgba(255,225,77,0.7)';
        ctx.lineWidth = 1;
        ctx.beginPath();
        ctx.ellipse(x, y, ra, Math.max(rb, 0.5), b === 0 ? (a >= c ? 0 : Math.PI / 2) : -ang, 0, 2 * Math.PI);
        ctx.stroke();
      }
      // velocity arrow, 1 s of travel, open head (screen y is flipped)
      const vx = t.pose.velocity[0] * ARROW_S * s, vy = -t.pose.velocity[1] * ARROW_S * s;
      const vl = Math.hypot(vx, vy);
      if (vl > TARGET_RADIUS_PX + 2) {
        const ux = vx / vl, uy = vy / vl;
        ctx.strokeStyle = VELOCITY_COLOUR;
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.moveTo(x, y); ctx.lineTo(x + vx, y + vy);
        ctx.moveTo(x + vx, y + vy); ctx.lineTo(x + vx - 7 * ux + 4 * uy, y + vy - 7 * uy - 4 * ux);
        ctx.moveTo(x + vx, y + vy); ctx.lineTo(x + vx - 7 * ux - 4 * uy, y + vy - 7 * uy + 4 * ux);
        ctx.stroke();
        d.velocityTip = [x + vx, y + vy];
      }
      // heading arrow, fixed length, filled head
      const yaw = headingOf(t.pose);
      if (yaw !== undefined) {
        const ux = Math.cos(yaw), uy = -Math.sin(yaw);
        const tx = x + HEADING_PX * ux, ty = y + HEADING_PX * uy;
        ctx.strokeStyle = HEADING_COLOUR;
        ctx.fillStyle = HEADING_COLOUR;
        ctx.lineWidth = 3;
        ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(tx - 6 * ux, ty - 6 * uy); ctx.stroke();
        ctx.beginPath();
        ctx.moveTo(tx, ty); ctx.lineTo(tx - 9 * ux + 5 * uy, ty - 9 * uy - 5 * ux); ctx.lineTo(tx - 9 * ux - 5 * uy, ty - 9 * uy + 5 * ux);
        ctx.closePath(); ctx.fill();
        d.yaw = yaw;
        d.headingTip = [tx, ty];
      }
      ctx.beginPath();
      ctx.arc(x, y, TARGET_RADIUS_PX, 0, 2 * Math.PI);
      if (stale) {
        ctx.strokeStyle = TARGET_COLOUR;
        ctx.lineWidth = 2;
        ctx.stroke();
      } else {
        ctx.fillStyle = TARGET_COLOUR;
        ctx.fill();
      }
      // labels on the right, or on the left when the heading arrow points right (so it does not cross them)
      const left = yaw !== undefined && Math.cos(yaw) > 0.3;
      ctx.font = '11px system-ui, sans-serif';
      ctx.fillStyle = '#e6edf3';
      ctx.textAlign = left ? 'right' : 'left';
      ctx.fillText(t.id, left ? x - TARGET_RADIUS_PX - 3 : x + TARGET_RADIUS_PX + 3, y - TARGET_RADIUS_PX);
      ctx.textAlign = 'left';
      // marker ID badge below the track name: dark text in a light box
      const mid = markerIdOf(t.pose);
      if (mid !== undefined) {
        const text = idLabel(mid);
        ctx.font = 'bold 11px system-ui, sans-serif';
        const w = ctx.measureText(text).width + 8;
        const box = { x: left ? x - TARGET_RADIUS_PX - 2 - w : x + TARGET_RADIUS_PX + 2, y: y + 1, w, h: 15, text };
        ctx.fillStyle = ID_BADGE_FILL;
        ctx.fillRect(box.x, box.y, box.w, box.h);
        ctx.fillStyle = ID_BADGE_TEXT;
        ctx.fillText(text, box.x + 4, box.y + 11.5);
        d.markerId = mid;
        d.idBox = box;
      }
      drawn[t.id] = d;
    }
    this.drawn.targets = drawn;
  }
}
