// Target paths on the floor: functions of time (s) → world [x, y] in metres, or null while the target is hidden.
import { mulberry32 } from '@roundel/geometry';

import type { Vec2 } from '@roundel/geometry';
export type { Vec2 };
export type Path = (tS: number) => Vec2 | null;

/** Straight segments through `points` at `speedMps`, optionally waiting `startDelayS` first and holding at the end. */
export function waypointsPath(points: Vec2[], speedMps: number, startDelayS = 0): Path {
  if (points.length < 1) throw new Error('waypointsPath: points must have at least one point');
  if (!(speedMps > 0)) throw new Error(`waypointsPath: speedMps must be > 0, got ${speedMps}`);
  const cum = [0];
  for (let i = 1; i < points.length; i++)
    cum.push(cum[i - 1] + Math.hypot(points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]));
  return (tS) => {
    const s = Math.max(0, tS - startDelayS) * speedMps;
    for (let i = 1; i < points.length; i++)
      if (s <= cum[i]) {
        const f = cum[i] > cum[i - 1] ? (s - cum[i - 1]) / (cum[i] - cum[i - 1]) : 1;
        return [points[i - 1][0] + f * (points[i][0] - points[i - 1][0]), points[i - 1][1] + f * (points[i][1] - points[i - 1][1])];
      }
    return [...points[points.length - 1]] as Vec2;
  };
}

/** Total duration of a waypoints path, s. */
export function waypointsDurationS(points: Vec2[], speedMps: number, startDelayS = 0): number {
  let len = 0;
  for (let i = 1; i < points.length; i++) len += Math.hypot(points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]);
  return startDelayS + len / speedMps;
}

/** A line crossing: from `a` to `b` and back, forever, at `speedMps`. */
export function lineCrossingPath(a: Vec2, b: Vec2, speedMps: number): Path {
  const len = Math.hypot(b[0] - a[0], b[1] - a[1]);
  const period = (2 * len) / speedMps;
  return (tS) => {
    const ph = ((tS % period) + period) % period;
    const f = ph < period / 2 ? ph / (period / 2) : 2 - ph / (period / 2);
    return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
  };
}

/** Figure eight (lemniscate of Gerono) around `centre` with half-extents `halfWidthM` × `halfHeightM`, one loop per `periodS`. */
export function figureEightPath(centre: Vec2, halfWidthM: number, halfHeightM: number, periodS: number, phaseS = 0): Path {
  const w = (2 * Math.PI) / periodS;
  return (tS) => {
    const a = w * (tS + phaseS);
    return [centre[0] + halfWidthM * Math.sin(a), centre[1] + halfHeightM * Math.sin(a) * Math.cos(a)];
  };
}

/** Deterministic random walk inside [minX, maxX] × [minY, maxY], speed about `speedMps`, heading changes smoothly. */
export function randomWalkPath(
  seed: number,
  bounds: { minX: number; maxX: number; minY: number; maxY: number },
  speedMps: number,
  start?: Vec2,
): Path {
  const rand = mulberry32(seed);
  const stepS = 0.01;
  const pts: Vec2[] = [start ?? [(bounds.minX + bounds.maxX) / 2, (bounds.minY + bounds.maxY) / 2]];
  let heading = rand() * 2 * Math.PI;
  const extend = (n: number) => {
    while (pts.length <= n) {
      const [x, y] = pts[pts.length - 1];
      heading += (rand() - 0.5) * 0.3;
      let nx = x + Math.cos(heading) * speedMps * stepS;
      let ny = y + Math.sin(heading) * speedMps * stepS;
      if (nx < bounds.minX || nx > bounds.maxX) {
        heading = Math.PI - heading;
        nx = Math.min(bounds.maxX, Math.max(bounds.minX, nx));
      }
      if (ny < bounds.minY || ny > bounds.maxY) {
        heading = -heading;
        ny = Math.min(bounds.maxY, Math.max(bounds.minY, ny));
      }
      pts.push([nx, ny]);
    }
  };
  return (tS) => {
    const k = Math.max(0, tS / stepS);
    const i = Math.floor(k);
    extend(i + 1);
    const f = k - i;
    return [pts[i][0] + f * (pts[i + 1][0] - pts[i][0]), pts[i][1] + f * (pts[i + 1][1] - pts[i][1])];
  };
}

/** The same path, hidden (occluded) during each [fromS, toS) interval. */
export function occluded(path: Path, intervals: [number, number][]): Path {
  return (tS) => (intervals.some(([a, b]) => tS >= a && tS < b) ? null : path(tS));
}

/** A path that jumps: `before` until `atS`, then `after` (a target carried away by hand). */
export function switchPath(before: Path, after: Path, atS: number): Path {
  return (tS) => (tS < atS ? before(tS) : after(tS));
}

/** Constant position. */
export function stillPath(p: Vec2): Path {
  return () => [p[0], p[1]];
}

/**
 * A robot's path: straight segments through `points`, each driven from a stop to a stop on a trapezoidal speed profile
 * (accelerate at `accelMps2` to `speedMps`, cruise, brake), as a differential-drive robot that turns in place does.
 * Returns the path and the time each point is reached, s (after `startDelayS`).
 */
export function robotPath(points: Vec2[], speedMps: number, accelMps2: number, startDelayS = 0): { path: Path; arriveS: number[] } {
  if (points.length < 1) throw new Error('robotPath: points must have at least one point');
  if (!(speedMps > 0) || !(accelMps2 > 0)) throw new Error(`robotPath: speedMps and accelMps2 must be > 0, got ${speedMps}, ${accelMps2}`);
  const segs: { t0: number; dur: number; len: number; v: number; ta: number }[] = [];
  const arriveS = [startDelayS];
  let t = startDelayS;
  for (let i = 1; i < points.length; i++) {
    const len = Math.hypot(points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]);
    // peak speed v (cruise when the segment is long enough), time to reach it ta
    const v = Math.min(speedMps, Math.sqrt(len * accelMps2)),
      ta = v / accelMps2;
    const dur = len > 0 ? 2 * ta + (len - v * ta) / v : 0;
    segs.push({ t0: t, dur, len, v, ta });
    t += dur;
    arriveS.push(t);
  }
  const path: Path = (tS) => {
    for (let i = 0; i < segs.length; i++) {
      const s = segs[i];
      if (tS > s.t0 + s.dur && i < segs.length - 1) continue;
      const u = Math.min(Math.max(0, tS - s.t0), s.dur);
      let d: number;
      if (u < s.ta) d = 0.5 * accelMps2 * u * u;
      else if (u < s.dur - s.ta) d = 0.5 * s.v * s.ta + s.v * (u - s.ta);
      else {
        const r = s.dur - u;
        d = s.len - 0.5 * accelMps2 * r * r;
      }
      const f = s.len > 0 ? d / s.len : 1;
      return [points[i][0] + f * (points[i + 1][0] - points[i][0]), points[i][1] + f * (points[i + 1][1] - points[i][1])];
    }
    return [...points[0]] as Vec2;
  };
  return { path, arriveS };
}
