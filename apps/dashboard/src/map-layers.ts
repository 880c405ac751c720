// The map's layers, drawn in this order: floor grid and axes, camera footprints by state, a running registration's
// overlaps and proposed outlines, targets (trails, covariance ellipses, velocity and heading arrows, marker ID badges),
// scale bar.
import { ELLIPSE_SIGMA, TARGET_RADIUS_PX, HANDLE_RADIUS_PX, ARROW_S, HEADING_PX, TRAIL_S, type DrawnTarget } from './map-types.ts';
import {
  FOOTPRINT_FILL_ALPHA,
  HEADING_COLOUR,
  ID_BADGE_FILL,
  ID_BADGE_TEXT,
  OVERLAP_FILL_ALPHA,
  PROPOSED_COLOUR,
  STATE_COLOURS,
  TARGET_COLOUR,
  VELOCITY_COLOUR,
} from './palette.ts';
import { headingOf, idLabel, markerIdOf } from './targets.ts';
import { centroid } from './footprint.ts';
import type { MapView } from './map-view.ts';

/** Grid step in metres: 1, 2 or 5 × 10^k, about 80 px on screen. */
function gridStepM(m: MapView): number {
  const raw = 80 / m.view.scale;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

export function drawGrid(m: MapView): void {
  const ctx = m.ctx;
  const step = gridStepM(m);
  const [x0, y1] = m.screenToWorld(0, 0);
  const [x1, y0] = m.screenToWorld(m.widthPx, m.heightPx);
  ctx.lineWidth = 1;
  ctx.strokeStyle = '#1c252e';
  ctx.beginPath();
  for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
    const sx = Math.round(m.worldToScreen(x, 0)[0]) + 0.5;
    ctx.moveTo(sx, 0);
    ctx.lineTo(sx, m.heightPx);
  }
  for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
    const sy = Math.round(m.worldToScreen(0, y)[1]) + 0.5;
    ctx.moveTo(0, sy);
    ctx.lineTo(m.widthPx, sy);
  }
  ctx.stroke();
  // axes: x red, y green, 1 grid step long arrows from the origin
  const [ox, oy] = m.worldToScreen(0, 0);
  ctx.lineWidth = 2;
  ctx.strokeStyle = '#d9534f';
  ctx.beginPath();
  ctx.moveTo(ox, oy);
  ctx.lineTo(ox + step * m.view.scale, oy);
  ctx.stroke();
  ctx.strokeStyle = '#5cb85c';
  ctx.beginPath();
  ctx.moveTo(ox, oy);
  ctx.lineTo(ox, oy - step * m.view.scale);
  ctx.stroke();
  ctx.fillStyle = '#8a96a3';
  ctx.font = '11px system-ui, sans-serif';
  ctx.fillText('x', ox + step * m.view.scale + 4, oy + 4);
  ctx.fillText('y', ox - 3, oy - step * m.view.scale - 6);
}

export function drawScaleBar(m: MapView): void {
  const ctx = m.ctx;
  const step = gridStepM(m);
  const px = step * m.view.scale;
  const x = 16,
    y = m.heightPx - 18;
  ctx.fillStyle = 'rgba(15,20,25,0.8)';
  ctx.fillRect(x - 6, y - 18, px + 60, 28);
  ctx.strokeStyle = '#e6edf3';
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x, y - 5);
  ctx.lineTo(x, y);
  ctx.lineTo(x + px, y);
  ctx.lineTo(x + px, y - 5);
  ctx.stroke();
  ctx.fillStyle = '#e6edf3';
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(step >= 1 ? `${step} m` : `${Math.round(step * 1000)} mm`, x + px + 6, y);
}

export function drawCameras(m: MapView): void {
  const ctx = m.ctx;
  const drawn: MapView['drawn']['cameras'] = {};
  ctx.font = '12px system-ui, sans-serif';
  ctx.textAlign = 'center';
  for (const s of m.slots) {
    if (!s.empty) continue;
    const [sx, sy] = m.worldToScreen(s.positionM[0], s.positionM[1]);
    ctx.strokeStyle = '#4a5561';
    ctx.setLineDash([4, 4]);
    ctx.lineWidth = 1;
    ctx.strokeRect(sx - 14, sy - 10, 28, 20);
    ctx.setLineDash([]);
    ctx.fillStyle = '#6b7785';
    ctx.fillText(`${s.slot} (empty)`, sx, sy + 24);
  }
  for (const c of m.cameras) {
    const colour = STATE_COLOURS[c.state];
    const pts = c.footprint.map(([x, y]) => m.worldToScreen(x, y));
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
    const centre = m.worldToScreen(c.positionM[0], c.positionM[1]);
    ctx.fillStyle = colour;
    ctx.beginPath();
    ctx.arc(centre[0], centre[1], 3, 0, 2 * Math.PI);
    ctx.fill();
    if (m.onCameraDrop) {
      ctx.strokeStyle = colour;
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.arc(centre[0], centre[1], HANDLE_RADIUS_PX - 2, 0, 2 * Math.PI);
      ctx.stroke();
    }
    ctx.fillStyle = '#e6edf3';
    ctx.fillText(c.label, centre[0], centre[1] - 8);
    ctx.fillStyle = colour;
    ctx.fillText(c.state, centre[0], centre[1] + 16);
    drawn[c.slot] = { state: c.state, colour, centre, corners: c.corners.map(([x, y]) => m.worldToScreen(x, y)) };
  }
  ctx.textAlign = 'start';
  m.drawn.cameras = drawn;
}

export function drawRegistration(m: MapView): void {
  const reg = m.registration;
  if (!reg) {
    m.drawn.registration = null;
    return;
  }
  const ctx = m.ctx;
  const drawn: NonNullable<MapView['drawn']['registration']> = { overlaps: {}, proposed: {} };
  const path = (poly: [number, number][]) => {
    ctx.beginPath();
    poly.forEach(([x, y], i) => {
      const [sx, sy] = m.worldToScreen(x, y);
      if (i) ctx.lineTo(sx, sy);
      else ctx.moveTo(sx, sy);
    });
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
    const [cx, cy] = m.worldToScreen(c[0], c[1]);
    ctx.fillStyle = 'rgba(15,20,25,0.85)';
    const w = ctx.measureText(o.label).width + 8;
    ctx.fillRect(cx - w / 2, cy - 9, w, 17);
    ctx.fillStyle = o.colour;
    ctx.fillText(o.label, cx, cy + 4);
    drawn.overlaps[o.key] = { colour: o.colour, centre: [cx, cy], polygon: o.polygon.map(([x, y]) => m.worldToScreen(x, y)) };
  }
  ctx.textAlign = 'start';
  ctx.strokeStyle = PROPOSED_COLOUR;
  ctx.lineWidth = 1.5;
  ctx.setLineDash([8, 5]);
  for (const p of reg.proposed) {
    path(p.footprint);
    ctx.stroke();
    drawn.proposed[p.slot] = { corners: p.corners.map(([x, y]) => m.worldToScreen(x, y)) };
  }
  ctx.setLineDash([]);
  m.drawn.registration = drawn;
}

export function drawTargets(m: MapView): void {
  const ctx = m.ctx;
  const drawn: Record<string, DrawnTarget> = {};
  const now = m.hubNowMs;
  const s = m.view.scale;
  // trails: a few strokes per target with rising opacity, oldest first
  const BUCKETS = 5;
  ctx.lineWidth = 2;
  ctx.strokeStyle = TARGET_COLOUR;
  for (let b = 0; b < BUCKETS; b++) {
    const from = now - TRAIL_S * 1000 * (1 - b / BUCKETS),
      to = now - TRAIL_S * 1000 * (1 - (b + 1) / BUCKETS);
    ctx.globalAlpha = 0.1 + 0.5 * (b / (BUCKETS - 1));
    ctx.beginPath();
    for (const t of m.tracks.values()) {
      let started = false;
      for (const p of t.trail) {
        if (p[0] < from - 40) continue;
        if (p[0] > to) break;
        const [x, y] = m.worldToScreen(p[1], p[2]);
        if (started) ctx.lineTo(x, y);
        else {
          ctx.moveTo(x, y);
          started = true;
        }
      }
    }
    ctx.stroke();
  }
  ctx.globalAlpha = 1;
  for (const t of m.tracks.values()) {
    const p = t.pose.position;
    const [x, y] = m.worldToScreen(p[0], p[1]);
    const stale = now - t.lastMs > m.staleAfterMs;
    const d: DrawnTarget = { x, y, timeMs: t.lastMs };
    // covariance ellipse from the xy block: eigen-decomposition of [[a, b], [b, c]]
    const cv = t.pose.covariance;
    const a = cv[0],
      b = (cv[1] + cv[3]) / 2,
      c = cv[4];
    const tr = (a + c) / 2,
      dd = Math.sqrt(Math.max(0, ((a - c) / 2) ** 2 + b * b));
    const l1 = Math.max(0, tr + dd),
      l2 = Math.max(0, tr - dd);
    const ang = Math.atan2(l1 - a, b || 1e-300);
    const ra = ELLIPSE_SIGMA * Math.sqrt(l1) * s,
      rb = ELLIPSE_SIGMA * Math.sqrt(l2) * s;
    if (ra > 1) {
      ctx.strokeStyle = 'rgba(255,225,77,0.7)';
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.ellipse(x, y, ra, Math.max(rb, 0.5), b === 0 ? (a >= c ? 0 : Math.PI / 2) : -ang, 0, 2 * Math.PI);
      ctx.stroke();
    }
    // velocity arrow, 1 s of travel, open head (screen y is flipped)
    const vx = t.pose.velocity[0] * ARROW_S * s,
      vy = -t.pose.velocity[1] * ARROW_S * s;
    const vl = Math.hypot(vx, vy);
    if (vl > TARGET_RADIUS_PX + 2) {
      const ux = vx / vl,
        uy = vy / vl;
      ctx.strokeStyle = VELOCITY_COLOUR;
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + vx, y + vy);
      ctx.moveTo(x + vx, y + vy);
      ctx.lineTo(x + vx - 7 * ux + 4 * uy, y + vy - 7 * uy - 4 * ux);
      ctx.moveTo(x + vx, y + vy);
      ctx.lineTo(x + vx - 7 * ux - 4 * uy, y + vy - 7 * uy + 4 * ux);
      ctx.stroke();
      d.velocityTip = [x + vx, y + vy];
    }
    // heading arrow, fixed length, filled head
    const yaw = headingOf(t.pose);
    if (yaw !== undefined) {
      const ux = Math.cos(yaw),
        uy = -Math.sin(yaw);
      const tx = x + HEADING_PX * ux,
        ty = y + HEADING_PX * uy;
      ctx.strokeStyle = HEADING_COLOUR;
      ctx.fillStyle = HEADING_COLOUR;
      ctx.lineWidth = 3;
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(tx - 6 * ux, ty - 6 * uy);
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(tx, ty);
      ctx.lineTo(tx - 9 * ux + 5 * uy, ty - 9 * uy - 5 * ux);
      ctx.lineTo(tx - 9 * ux - 5 * uy, ty - 9 * uy + 5 * ux);
      ctx.closePath();
      ctx.fill();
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
  m.drawn.targets = drawn;
}
