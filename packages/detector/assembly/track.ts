// Tracked targets: the fill-free fast path from last frame's ellipses, re-centring on two chords when it
// misses, searches confined to a window around the last position, and labelling the targets found so that the
// full scan after them does not fill them again.

import { R_OUTER_A, R_OUTER_ANGLE, R_OUTER_B, R_OUTER_CX, R_OUTER_CY, ST_FAST_OK, ST_FAST_REFIT } from '../src/layout';
import { H, W, lab, labelBase, labelP, lumaP, pix, recordAt, resCap, resCount, stAdd } from './memory';
import { classifyByMap } from './fill';
import { rI_a, rI_ang, rI_b, rI_cx, rI_cy, rDiscLevel, rO_a, rO_ang, rO_b, rO_cx, rO_cy, rRingLevel, refineFast, setTrackMode } from './refine';
import { acceptRefined, confX0, confX1, confY0, confY1, confine, isDuplicate, tryRing } from './candidate';
import { trySeeds } from './scan';

/**
 * Labels the inside of every record's outer ellipse grown by grow px (the ring, its disc and the blurred edge),
 * so a full scan after the tracked searches neither seeds nor fills there: targets already found this frame
 * are not filled and refined again. Returns the pixels labelled.
 */
export function labelFound(grow: f64): i32 {
  let total = 0;
  const ep = <u8>labelBase;
  for (let r = 0; r < resCount; r++) {
    const p = recordAt(r);
    const cx = load<f64>(p, R_OUTER_CX << 3), cy = load<f64>(p, R_OUTER_CY << 3);
    const A = load<f64>(p, R_OUTER_A << 3) + grow, B = load<f64>(p, R_OUTER_B << 3) + grow, ang = load<f64>(p, R_OUTER_ANGLE << 3);
    const c = Math.cos(ang), s = Math.sin(ang);
    const ia = 1 / (A * A), ib = 1 / (B * B);
    // conic in (dx, dy) = (x - cx, y - cy): P dx^2 + 2 Q dx dy + R dy^2 = 1
    const P = c * c * ia + s * s * ib, Q = c * s * (ia - ib), R = s * s * ia + c * c * ib;
    const ey = Math.sqrt(A * A * s * s + B * B * c * c);
    const y0 = max(0, <i32>Math.ceil(cy - ey)), y1 = min(H - 1, <i32>Math.floor(cy + ey));
    for (let y = y0; y <= y1; y++) {
      const dy = <f64>y - cy;
      const d = Q * Q * dy * dy - P * (R * dy * dy - 1);
      if (d < 0) continue;
      const sq = Math.sqrt(d);
      const xa = max(0, <i32>Math.ceil(cx + (-Q * dy - sq) / P)), xb = min(W - 1, <i32>Math.floor(cx + (-Q * dy + sq) / P));
      if (xb < xa) continue;
      memory.fill(labelP + <usize>(y * W + xa), ep, <usize>(xb - xa + 1));
      total += xb - xa + 1;
    }
  }
  return total;
}

/** Clamps a tracked target's window to the frame into confX0..confY1 and confines this search's fills to it (one threshold, tracked refinement). */
function confineToWindow(x0: i32, y0: i32, x1: i32, y1: i32): void {
  confine(max(0, x0), max(0, y0), min(W - 1, x1), min(H - 1, y1));
  classifyByMap(false);
  setTrackMode(true);
}

/** Ring scan of the rectangle [x0, x1] x [y0, y1] with one threshold (tracked target). Returns records added. */
export function searchRegion(x0: i32, y0: i32, x1: i32, y1: i32, thr: i32): i32 {
  const start = resCount;
  confineToWindow(x0, y0, x1, y1);
  const tv = i8x16.splat(<i8>thr);
  for (let y = confY0; y <= confY1; y++) {
    const row = y * W;
    for (let x = confX0; x <= confX1; x += 16) {
      let m = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + x)), tv));
      const rem = confX1 - x + 1;
      if (rem < 16) m &= (1 << rem) - 1;
      if (!trySeeds(m, x, y, thr)) return resCount - start;
    }
  }
  return resCount - start;
}

/**
 * Tracked target: walks from its last centre (cx, cy) up, down, left and right for at most reach pixels
 * to the first pixel darker than thr and tries it as a ring seed, fills confined to [x0, x1] x [y0, y1].
 * Returns records added (0 or 1).
 */
export function searchTrack(cx: f64, cy: f64, reach: i32, x0: i32, y0: i32, x1: i32, y1: i32, thr: i32): i32 {
  confineToWindow(x0, y0, x1, y1);
  x0 = confX0;
  y0 = confY0;
  x1 = confX1;
  y1 = confY1;
  if (resCount >= resCap || x0 >= x1 || y0 >= y1) return 0;
  const ix = <i32>Math.round(cx);
  const iy = <i32>Math.round(cy);
  if (ix < x0 || ix > x1 || iy < y0 || iy > y1) return 0;
  const start = resCount;
  for (let d = 0; d < 4; d++) {
    const sx = d == 2 ? -1 : d == 3 ? 1 : 0;
    const sy = d == 0 ? -1 : d == 1 ? 1 : 0;
    let x = ix, y = iy;
    for (let k = 0; k <= reach; k++) {
      if (x < x0 || x > x1 || y < y0 || y > y1) break;
      const i = y * W + x;
      if (lab(i) >= labelBase) break;
      if (pix(i) < thr) {
        if (tryRing(x, y, thr)) return resCount - start;
        break;
      }
      x += sx;
      y += sy;
    }
  }
  return resCount - start;
}

/**
 * Tracked target, fast path: refines straight from last frame's outer and inner ellipses (no fills, nothing
 * labelled) and applies the refined tests. Returns records added (0 or 1); on 0 the caller falls back to
 * searchTrack. Full scans skip the ring again through isDuplicate.
 */
export function trackFast(ocx: f64, ocy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64, thr: i32): i32 {
  if (resCount >= resCap) return 0;
  if (!(ob > 2) || !(ib > 1) || ocx - oa < 2 || ocy - oa < 2 || ocx + oa > <f64>(W - 3) || ocy + oa > <f64>(H - 3)) return 0;
  if (isDuplicate(ocx, ocy, oa)) return 0;
  setTrackMode(true);
  if (refineFast(ocx, ocy, oa, ob, oang, icx, icy, ia, ib, iang) != 0) return 0;
  // the ellipse may not have moved far from the prediction (else the short profiles saw the wrong edges)
  let dc = Math.sqrt((rO_cx - ocx) * (rO_cx - ocx) + (rO_cy - ocy) * (rO_cy - ocy));
  if (dc > 0.1 * oa + 1.5 || Math.abs(rO_a / oa - 1) > 0.15 || Math.abs(rO_b / ob - 1) > 0.15) return 0;
  if (dc > 0.5) {
    stAdd(ST_FAST_REFIT, 1);
    // the prediction was off by more than half a pixel: the profiles' ends may have reached into the edges,
    // so sample again around the refined ellipses
    const dx = rI_cx - rO_cx, dy = rI_cy - rO_cy;
    const ncx = rO_cx, ncy = rO_cy, na = rO_a, nb = rO_b, nang = rO_ang, nia = rI_a, nib = rI_b, niang = rI_ang;
    if (refineFast(ncx, ncy, na, nb, nang, ncx + dx, ncy + dy, nia, nib, niang) != 0) return 0;
    dc = Math.sqrt((rO_cx - ocx) * (rO_cx - ocx) + (rO_cy - ocy) * (rO_cy - ocy));
    if (dc > 0.1 * oa + 1.5 || Math.abs(rO_a / oa - 1) > 0.15 || Math.abs(rO_b / ob - 1) > 0.15) return 0;
  }
  const nD = Math.PI * rI_a * rI_b;
  const nR = Math.PI * rO_a * rO_b - nD;
  const ex = Math.sqrt(rO_a * rO_a * Math.cos(rO_ang) * Math.cos(rO_ang) + rO_b * rO_b * Math.sin(rO_ang) * Math.sin(rO_ang));
  const ey = Math.sqrt(rO_a * rO_a * Math.sin(rO_ang) * Math.sin(rO_ang) + rO_b * rO_b * Math.cos(rO_ang) * Math.cos(rO_ang));
  const bx0 = <i32>Math.floor(rO_cx - ex + 0.5), by0 = <i32>Math.floor(rO_cy - ey + 0.5);
  const bx1 = <i32>Math.floor(rO_cx + ex + 0.5), by1 = <i32>Math.floor(rO_cy + ey + 0.5);
  if (!acceptRefined(Math.round(nR), Math.round(nD), rRingLevel, rDiscLevel, thr, bx0, by0, bx1, by1, ocx, ocy, 0, false)) return 0;
  stAdd(ST_FAST_OK, 1);
  return 1;
}

/**
 * From pixel (x, y) inside the disc (not darker than thr), steps by (sx, sy) over the bright disc and the
 * dark ring and returns the distance to the ring's outer edge, where the luma rises back through thr
 * (interpolated); -1 when the start is dark or the edge is not within maxSteps inside the frame.
 */
function walkToOuterEdge(x: i32, y: i32, sx: i32, sy: i32, maxSteps: i32, thr: i32): f64 {
  if (x < 0 || y < 0 || x >= W || y >= H || pix(y * W + x) < thr) return -1;
  let inRing = false;
  let prev = pix(y * W + x);
  for (let k = 1; k <= maxSteps; k++) {
    x += sx;
    y += sy;
    if (x < 0 || y < 0 || x >= W || y >= H) return -1;
    const v = pix(y * W + x);
    if (!inRing) {
      if (v < thr) inRing = true;
    } else if (v >= thr) {
      return <f64>(k - 1) + <f64>(thr - prev) / <f64>(v - prev);
    }
    prev = v;
  }
  return -1;
}

/**
 * Tracked target the fast path missed (it moved further than its prediction allows): estimates the centre
 * from the midpoints of a horizontal and a vertical chord of the outer edge at threshold thr, through the
 * predicted centre (which must still lie in the white disc), using the last outer ellipse's shape, then runs
 * trackFast from there. Returns records added (0 or 1).
 */
export function trackRecentre(ocx: f64, ocy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64, thr: i32): i32 {
  if (resCount >= resCap || !(ob > 2) || !(ib > 1)) return 0;
  const reach = <i32>Math.ceil(1.6 * oa) + 2;
  const ix = <i32>Math.round(ocx), iy = <i32>Math.round(ocy);
  const l = walkToOuterEdge(ix, iy, -1, 0, reach, thr);
  const r = walkToOuterEdge(ix, iy, 1, 0, reach, thr);
  if (l < 0 || r < 0) return 0;
  const mx = <f64>ix + 0.5 * (r - l);
  const jx = <i32>Math.round(mx);
  const u = walkToOuterEdge(jx, iy, 0, -1, reach, thr);
  const d = walkToOuterEdge(jx, iy, 0, 1, reach, thr);
  if (u < 0 || d < 0) return 0;
  const my = <f64>iy + 0.5 * (d - u);
  // midpoints of chords of the conic P dx^2 + 2 Q dx dy + R dy^2 = 1 about (cx, cy): horizontal ones lie on
  // x = cx - (Q / P)(y - cy), vertical ones on y = cy - (Q / R)(x - cx); solve both for the centre
  const c = Math.cos(oang), s = Math.sin(oang);
  const ka = 1 / (oa * oa), kb = 1 / (ob * ob);
  const P = c * c * ka + s * s * kb, Q = c * s * (ka - kb), R = s * s * ka + c * c * kb;
  const g = Q / P, h = Q / R;
  // cx + g cy = mx + g iy ; h cx + cy = my + h jx
  const e1 = mx + g * <f64>iy, e2 = my + h * <f64>jx;
  const det = 1 - g * h;
  if (!(det > 0.05)) return 0;
  const cx = (e1 - g * e2) / det, cy = (e2 - h * e1) / det;
  const dx = cx - ocx, dy = cy - ocy;
  if (dx * dx + dy * dy > 0.25 * oa * oa) return 0;
  return trackFast(cx, cy, oa, ob, oang, icx + dx, icy + dy, ia, ib, iang, thr);
}
