// Draws the tracking overlay in frame pixels: hand-off edge band, detected rings, centres, ids and camera-frame positions.
import type { DetectedTarget } from '@roundel/protocol';

export interface OverlayFrame {
  width: number;
  height: number;
  targets: DetectedTarget[];
  /** Hand-off band width as a fraction of the frame (the hub's edgeThreshold, default 0.15). */
  edgeThreshold: number;
  /** Dim the rings when the data is old (paused or no frames). */
  stale: boolean;
}

/** Canvas coordinates of pixel (u, v): pixel i is centred at u = i and covers [i - 0.5, i + 0.5). */
const cu = (u: number) => u + 0.5;

/**
 * Sizes an overlay canvas for a W × H frame to as many pixels as the screen shows (at most the frame's) and clears
 * it; returns its context with an identity transform, the canvas size and the frame → canvas scale k.
 */
export function clearOverlay(
  canvas: HTMLCanvasElement,
  W: number,
  H: number,
): { ctx: CanvasRenderingContext2D; cw: number; ch: number; k: number } | null {
  const screenPx = Math.max(1, canvas.clientWidth, canvas.clientHeight * (W / H)) * (window.devicePixelRatio || 1);
  const k = Math.min(1, screenPx / W);
  const cw = Math.max(1, Math.round(W * k)),
    ch = Math.max(1, Math.round(H * k));
  if (canvas.width !== cw || canvas.height !== ch) {
    canvas.width = cw;
    canvas.height = ch;
  }
  const ctx = canvas.getContext('2d');
  if (!ctx) return null;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.clearRect(0, 0, cw, ch);
  return { ctx, cw, ch, k };
}

/**
 * Draws `f` on `canvas` (which CSS shows with object-fit: contain over the video). The canvas keeps the frame's aspect
 * but only as many pixels as the screen shows, so drawing stays cheap at 1080p.
 */
export function drawOverlay(canvas: HTMLCanvasElement, f: OverlayFrame): void {
  const { width: W, height: H } = f;
  const c = clearOverlay(canvas, W, H);
  if (!c) return;
  const { ctx, cw, ch } = c;
  ctx.setTransform(cw / W, 0, 0, ch / H, 0, 0);
  // line widths and text in screen pixels
  const scale = W / cw;

  // hand-off band: a target inside it makes the hub wake the neighbour on that side
  const bx = f.edgeThreshold * W,
    by = f.edgeThreshold * H;
  ctx.fillStyle = 'rgba(255, 196, 0, 0.16)';
  ctx.fillRect(0, 0, bx, H);
  ctx.fillRect(W - bx, 0, bx, H);
  ctx.fillRect(bx, 0, W - 2 * bx, by);
  ctx.fillRect(bx, H - by, W - 2 * bx, by);
  ctx.strokeStyle = 'rgba(255, 196, 0, 0.8)';
  ctx.lineWidth = 1.5 * scale;
  ctx.setLineDash([8 * scale, 6 * scale]);
  ctx.strokeRect(bx, by, W - 2 * bx, H - 2 * by);
  ctx.setLineDash([]);

  const colour = f.stale ? 'rgba(160, 160, 160, 0.8)' : 'rgb(0, 230, 90)';
  ctx.font = `${Math.round(14 * scale)}px system-ui, sans-serif`;
  ctx.textBaseline = 'top';
  f.targets.forEach((t, i) => {
    const e = t.ellipse;
    ctx.strokeStyle = colour;
    ctx.lineWidth = 2.5 * scale;
    ctx.beginPath();
    ctx.ellipse(cu(e.cx), cu(e.cy), e.a, e.b, e.angle, 0, 2 * Math.PI);
    ctx.stroke();
    // centre cross at the true-centre projection (u, v)
    const r = 6 * scale;
    ctx.lineWidth = 1.5 * scale;
    ctx.beginPath();
    ctx.moveTo(cu(t.u) - r, cu(t.v));
    ctx.lineTo(cu(t.u) + r, cu(t.v));
    ctx.moveTo(cu(t.u), cu(t.v) - r);
    ctx.lineTo(cu(t.u), cu(t.v) + r);
    ctx.stroke();
    // short label under the ring; the full position is in the side list
    const label = `#${t.id ?? i}` + (t.positionCam ? ` ${t.positionCam[2].toFixed(2)} m` : '');
    const m = ctx.measureText(label);
    const lx = Math.min(W - m.width - 4, Math.max(2, cu(e.cx) - m.width / 2));
    const ly = Math.min(H - 18 * scale, cu(e.cy) + Math.max(e.a, e.b) + 4 * scale);
    ctx.fillStyle = 'rgba(0, 0, 0, 0.6)';
    ctx.fillRect(lx - 2, ly - 1, m.width + 4, 16 * scale);
    ctx.fillStyle = colour;
    ctx.fillText(label, lx, ly);
  });
}
