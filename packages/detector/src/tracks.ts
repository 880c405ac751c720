// Tracking between frames: what the detector remembers of each target, the searches that find it again in the
// next frame (the wasm core's fast path, re-centring and window searches), and the tracks the frame leaves.

import type { DetectorOptions } from './options.ts';
import type { CoreExports } from './wasm.ts';
import type { Ellipse, Target } from './types.ts';
import { R_OUTER_A, R_OUTER_CX, R_OUTER_CY, RF } from './layout.ts';

/** Thresholds a lost track's window search tries, one after another (bisection of 0..255). */
const BISECT = [128, 64, 192, 32, 96, 160, 224, 16, 48, 80, 112, 144, 176, 208, 240];

export interface Track {
  cx: number;
  cy: number;
  a: number;
  x0: number;
  y0: number;
  x1: number;
  y1: number;
  threshold: number;
  misses: number;
  /** Last refined ellipses (found tracks only): the fast path refines straight from them. */
  outer?: Ellipse;
  inner?: Ellipse;
  /** Image motion of the centre per frame, px: the constant-velocity prediction the fast path tries first. */
  vx: number;
  vy: number;
  /** The motion hypothesis it tries when that prediction misses: zero (stopped) after a fast-path hit, else last frame's measured motion. */
  ax: number;
  ay: number;
  /** Set while searching: the fast path found it where one of the two motion hypotheses put it (viaAlt: the second one), or after re-centring (found). */
  viaFast: boolean;
  viaAlt: boolean;
  found: boolean;
}

/**
 * Searches every track in the frame the core holds (after beginFrame): 1. the fill-free fast path from the
 * predicted ellipses, 2. windows around the missed ones. Sets each track's viaFast / viaAlt / found; returns
 * whether a window search ran (its fills label pixels with its track's threshold: a full scan after it needs
 * fresh labels).
 */
export function searchTracks(ex: CoreExports, tracks: Track[], o: DetectorOptions): boolean {
  let missed = 0;
  for (const t of tracks) {
    t.viaFast = t.viaAlt = t.found = false;
    const te = t.misses === 0 ? t.outer : undefined,
      ti = t.inner;
    if (te && ti) {
      // predicted ellipses: last ones moved by the track's velocity (the fast path only looks a few pixels around them)
      const vx = t.vx,
        vy = t.vy;
      if (ex.trackFast(te.cx + vx, te.cy + vy, te.a, te.b, te.angle, ti.cx + vx, ti.cy + vy, ti.a, ti.b, ti.angle, t.threshold) > 0) {
        t.viaFast = true;
        continue;
      }
      // the motion changed: try the other hypothesis (a miss costs a fraction of a refinement)
      const ax = t.ax,
        ay = t.ay;
      if (
        Math.abs(ax - vx) + Math.abs(ay - vy) > 1 &&
        ex.trackFast(te.cx + ax, te.cy + ay, te.a, te.b, te.angle, ti.cx + ax, ti.cy + ay, ti.a, ti.b, ti.angle, t.threshold) > 0
      ) {
        t.viaFast = t.viaAlt = true;
        continue;
      }
      // further than either prediction: re-centre on two chords of the ring, then the fast path again (found,
      // but not as predicted: the next frame keeps the old velocity first)
      if (ex.trackRecentre(te.cx + vx, te.cy + vy, te.a, te.b, te.angle, ti.cx + vx, ti.cy + vy, ti.a, ti.b, ti.angle, t.threshold) > 0) {
        t.found = true;
        continue;
      }
    }
    missed++;
  }
  // 2. windows around the missed ones (fills, each with its track's threshold). When the first window searches
  // mostly fail the scene or the camera jumped: the full scan follows anyway, the rest would only add to it.
  let windowFills = false;
  if (missed > 0) {
    let hits = 0,
      fails = 0;
    for (const t of tracks) {
      if (t.viaFast || t.found) continue;
      if (fails >= 3 && fails > hits) break;
      const mw = Math.ceil((t.x1 - t.x0 + 1) * o.trackMargin) + 4;
      const mh = Math.ceil((t.y1 - t.y0 + 1) * o.trackMargin) + 4;
      const x0 = t.x0 - mw,
        y0 = t.y0 - mh,
        x1 = t.x1 + mw,
        y1 = t.y1 + mh;
      windowFills = true;
      let got = ex.searchTrack(t.cx, t.cy, Math.ceil(t.a * 1.5) + 4, x0, y0, x1, y1, t.threshold);
      if (got === 0 && t.misses > 0) got = ex.searchRegion(x0, y0, x1, y1, t.threshold); // lost: scan its whole window at the next bisection threshold
      if (got > 0) hits++;
      else fails++;
    }
  }
  return windowFills;
}

/** For each track, whether a record (count of them at f64 index base) near its last position and of similar size was found in the windows. */
export function matchTracks(tracks: Track[], f: Float64Array, base: number, count: number): boolean[] {
  const used = new Uint8Array(count);
  const found: boolean[] = new Array(tracks.length);
  for (let k = 0; k < tracks.length; k++) {
    const t = tracks[k],
      gate = 2 * t.a + 8;
    let best = -1,
      bestD = gate * gate;
    for (let i = 0; i < count; i++) {
      if (used[i]) continue;
      const r = base + i * RF;
      const dx = f[r + R_OUTER_CX] - t.cx,
        dy = f[r + R_OUTER_CY] - t.cy,
        d = dx * dx + dy * dy;
      const sz = f[r + R_OUTER_A] / t.a;
      if (d < bestD && sz > 0.5 && sz < 2) {
        bestD = d;
        best = i;
      }
    }
    if (best >= 0) used[best] = 1;
    found[k] = best >= 0;
  }
  return found;
}

/** The tracks a frame leaves: one per target found, and each missed old one (with its next search threshold) for keepLostFrames frames. */
export function nextTracks(old: Track[], found: boolean[], targets: Target[], keepLostFrames: number): Track[] {
  const next: Track[] = targets.map((t) => {
    // motion since last frame, from the nearest track that was seen then (none: a new or re-acquired target)
    let dx = 0,
      dy = 0,
      best = Infinity,
      from: Track | undefined;
    for (const o of old) {
      if (o.misses > 0) continue;
      const ddx = t.outer.cx - o.cx,
        ddy = t.outer.cy - o.cy,
        d = ddx * ddx + ddy * ddy,
        r = 2 * o.a + 8;
      if (d < r * r && d < best) ((best = d), (dx = ddx), (dy = ddy), (from = o));
    }
    // After a hit where the first hypothesis put it, the measured motion is the prediction and "stopped" the
    // alternative; after a hit on the second one, the measured motion first and the old prediction second.
    // After a miss (found by re-centring, a fill or the full scan) the old velocity comes first (a dropped
    // frame or a glitch leaves it unchanged), the measured jump second.
    // A first-hypothesis hit more than 2 px from its prediction (still close enough for the fast path) keeps the
    // old velocity as the alternative instead of "stopped", as a second-hypothesis hit does.
    let vx = dx,
      vy = dy,
      ax = 0,
      ay = 0;
    if (from !== undefined && !from.viaFast) ((vx = from.vx), (vy = from.vy), (ax = dx), (ay = dy));
    else if (from !== undefined && (from.viaAlt || (dx - from.vx) * (dx - from.vx) + (dy - from.vy) * (dy - from.vy) > 4))
      ((ax = from.vx), (ay = from.vy));
    return {
      cx: t.outer.cx,
      cy: t.outer.cy,
      a: t.outer.a,
      x0: t.bbox.x0,
      y0: t.bbox.y0,
      x1: t.bbox.x1,
      y1: t.bbox.y1,
      threshold: Math.round(0.5 * (t.ringBrightness + t.discBrightness)),
      misses: 0,
      outer: t.outer,
      inner: t.inner,
      vx,
      vy,
      ax,
      ay,
      viaFast: false,
      viaAlt: false,
      found: false,
    };
  });
  old.forEach((t, i) => {
    if (found[i]) return;
    // a full scan may have re-acquired it elsewhere; it is then among `next` already
    const again = targets.some((g) => Math.hypot(g.outer.cx - t.cx, g.outer.cy - t.cy) < 2 * t.a + 8);
    if (again || t.misses >= keepLostFrames) return;
    next.push({
      ...t,
      misses: t.misses + 1,
      threshold: BISECT[t.misses % BISECT.length],
      vx: 0,
      vy: 0,
      ax: 0,
      ay: 0,
      viaFast: false,
      viaAlt: false,
      found: false,
    });
  });
  return next;
}
