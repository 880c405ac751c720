import type { CameraModel, Ellipse, ScenePlanar, TruthCircleGrid, TruthMarker, Vec2, Vec3 } from './types.ts';
import { projectPoint } from './camera.ts';
import {
  canonicalRotation,
  castRay,
  circleGridLayout,
  planeToCamera,
  prepareCode,
  DEFAULT_INNER_DIAMETER_M,
  DEFAULT_OUTER_DIAMETER_M,
  type PreparedObject,
} from './objects.ts';

/** Area, centroid and moment ellipse (same second moments as a uniform ellipse) of a closed polygon in pixels. */
export function polygonMomentEllipse(pts: Vec2[]): { area: number; ellipse: Ellipse } {
  const n = pts.length,
    [ox, oy] = pts[0];
  let A = 0,
    Sx = 0,
    Sy = 0,
    Sxx = 0,
    Syy = 0,
    Sxy = 0;
  for (let k = 0; k < n; k++) {
    const x0 = pts[k][0] - ox,
      y0 = pts[k][1] - oy,
      x1 = pts[(k + 1) % n][0] - ox,
      y1 = pts[(k + 1) % n][1] - oy;
    const c = x0 * y1 - x1 * y0;
    A += c;
    Sx += (x0 + x1) * c;
    Sy += (y0 + y1) * c;
    Sxx += (x0 * x0 + x0 * x1 + x1 * x1) * c;
    Syy += (y0 * y0 + y0 * y1 + y1 * y1) * c;
    Sxy += (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c;
  }
  A /= 2;
  const cx = Sx / (6 * A),
    cy = Sy / (6 * A);
  const m20 = Sxx / (12 * A) - cx * cx,
    m02 = Syy / (12 * A) - cy * cy,
    m11 = Sxy / (24 * A) - cx * cy;
  const h = (m20 + m02) / 2,
    d = Math.hypot((m20 - m02) / 2, m11);
  let angle = 0.5 * Math.atan2(2 * m11, m20 - m02);
  if (angle <= -Math.PI / 2) angle += Math.PI;
  return { area: Math.abs(A), ellipse: { cx: cx + ox, cy: cy + oy, a: 2 * Math.sqrt(h + d), b: 2 * Math.sqrt(Math.max(0, h - d)), angle } };
}

function circlePoints(o: PreparedObject, radiusM: number, n: number): Vec3[] {
  const out: Vec3[] = [];
  for (let k = 0; k < n; k++) {
    const th = (2 * Math.PI * k) / n;
    out.push(planeToCamera(o, radiusM * Math.cos(th), radiusM * Math.sin(th)));
  }
  return out;
}

const BOUNDARY_POINTS = 720;

/** Yaw of a camera-frame direction d lying in a plane with normal n (toward the camera): frame x' = camera x projected on the plane, y' = x' × n. */
export function planeYaw(d: Vec3, n: Vec3): number {
  const xd = n[0];
  let x: Vec3 = [1 - xd * n[0], -xd * n[1], -xd * n[2]];
  let l = Math.hypot(x[0], x[1], x[2]);
  if (l < 1e-9) {
    const yd = n[1];
    x = [-yd * n[0], 1 - yd * n[1], -yd * n[2]];
    l = Math.hypot(x[0], x[1], x[2]);
  }
  x = [x[0] / l, x[1] / l, x[2] / l];
  const y: Vec3 = [x[1] * n[2] - x[2] * n[1], x[2] * n[0] - x[0] * n[2], x[0] * n[1] - x[1] * n[0]];
  return Math.atan2(d[0] * y[0] + d[1] * y[1] + d[2] * y[2], d[0] * x[0] + d[1] * x[1] + d[2] * x[2]);
}

function codeTruth(
  cam: CameraModel,
  o: PreparedObject,
  src: ScenePlanar,
  innerD: number,
  outerD: number,
  n: Vec3,
  centrePx: Vec2,
  k: number,
): Partial<TruthMarker> {
  const code = prepareCode(src.code!, innerD / 2, outerD / 2, k);
  const { canonical, rotation } = canonicalRotation(code.value, code.bits);
  const phi = code.phaseRad + (rotation * 2 * Math.PI) / code.bits;
  const d: Vec3 = [
    Math.cos(phi) * o.ex[0] + Math.sin(phi) * o.ey[0],
    Math.cos(phi) * o.ex[1] + Math.sin(phi) * o.ey[1],
    Math.cos(phi) * o.ex[2] + Math.sin(phi) * o.ey[2],
  ];
  const mid = (code.bandInnerM + code.bandOuterM) / 2;
  const zeroPhasePx = projectPoint(cam, planeToCamera(o, mid * Math.cos(phi), mid * Math.sin(phi)));
  return {
    id: src.code!.id ?? null,
    codeValue: canonical,
    zeroPhaseDirCam: d,
    yawRad: planeYaw(d, n),
    imageYawRad: Math.atan2(zeroPhasePx[1] - centrePx[1], zeroPhasePx[0] - centrePx[0]),
    zeroPhasePx,
  };
}

export function computeTruth(
  cam: CameraModel,
  objects: ScenePlanar[],
  prepared: PreparedObject[],
): { truth: TruthMarker[]; grids: TruthCircleGrid[] } {
  const truth: TruthMarker[] = [],
    grids: TruthCircleGrid[] = [];
  const W = cam.width,
    H = cam.height;
  const inside = (p: Vec2): boolean => p[0] >= 0 && p[0] <= W - 1 && p[1] >= 0 && p[1] <= H - 1;
  for (let k = 0; k < objects.length; k++) {
    const src = objects[k],
      o = prepared[k];
    if (src.kind === 'roundel') {
      const outerD = src.outerDiameterM ?? DEFAULT_OUTER_DIAMETER_M,
        innerD = src.innerDiameterM ?? DEFAULT_INNER_DIAMETER_M;
      const c = o.c;
      let n: Vec3 = [o.n[0], o.n[1], o.n[2]];
      if (n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0) n = [-n[0], -n[1], -n[2]];
      const outerPx = circlePoints(o, outerD / 2, BOUNDARY_POINTS).map((p) => projectPoint(cam, p));
      const innerPx = circlePoints(o, innerD / 2, BOUNDARY_POINTS).map((p) => projectPoint(cam, p));
      const finite = outerPx.every((p) => Number.isFinite(p[0])) && innerPx.every((p) => Number.isFinite(p[0]));
      const inFrame = finite && outerPx.every(inside);
      const others = prepared.filter((q) => q.index !== k);
      const samples = [
        ...circlePoints(o, (outerD / 2) * 0.995, 64),
        ...circlePoints(o, (outerD + innerD) / 4, 64),
        ...circlePoints(o, (innerD / 2) * 1.005, 32),
        ...circlePoints(o, (innerD / 2) * 0.5, 16),
        c,
      ];
      let hidden = 0;
      for (const p of samples) {
        if (!(p[2] > 0)) {
          hidden++;
          continue;
        }
        if (!Number.isNaN(castRay(others, p[0] / p[2], p[1] / p[2], p[2] * (1 - 1e-9)).value)) hidden++;
      }
      const occludedFraction = hidden / samples.length;
      const nanE: Ellipse = { cx: NaN, cy: NaN, a: NaN, b: NaN, angle: NaN };
      const outerM = finite ? polygonMomentEllipse(outerPx) : { area: NaN, ellipse: nanE };
      const innerM = finite ? polygonMomentEllipse(innerPx) : { area: NaN, ellipse: nanE };
      const centrePx = projectPoint(cam, c);
      const t: TruthMarker = {
        index: k,
        centrePx,
        position: [c[0], c[1], c[2]],
        normal: n,
        outerDiameterM: outerD,
        innerDiameterM: innerD,
        distanceM: Math.hypot(c[0], c[1], c[2]),
        visible: inFrame && occludedFraction === 0,
        inFrame,
        occludedFraction,
        outerRadiusPx: Math.sqrt(outerM.area / Math.PI),
        outerEllipsePx: outerM.ellipse,
        innerEllipsePx: innerM.ellipse,
      };
      if (src.code !== undefined) Object.assign(t, codeTruth(cam, o, src, innerD, outerD, n, centrePx, k));
      truth.push(t);
    } else if (src.kind === 'circleGrid') {
      const rows = src.rows ?? 4,
        cols = src.cols ?? 11,
        s = src.spacingM ?? 0.02;
      const lay = circleGridLayout(rows, cols, s);
      const pointsCam = lay.local.map(([x, y]) => planeToCamera(o, x, y));
      const imagePointsPx = pointsCam.map((p) => projectPoint(cam, p));
      grids.push({
        index: k,
        rows,
        cols,
        spacingM: s,
        dotDiameterM: src.dotDiameterM ?? 0.5 * s,
        objectPointsM: lay.object.map(([x, y]) => [x, y, 0] as Vec3),
        imagePointsPx,
        pointsCam,
        inFrame: imagePointsPx.every((p) => Number.isFinite(p[0]) && inside(p)),
      });
    }
  }
  return { truth, grids };
}
