import { loadOpenCV, type OpenCV } from './opencv.ts';
import type { CameraModel, Vec2, Vec3 } from './types.ts';
import { circleCentreBias } from './circle-bias.ts';
export { projectWithPose, distortToPixel, rodrigues } from './camera-math.ts';

/** One accepted view of the grid: image points and their object points in the same order. */
export interface CalibrationView {
  imagePoints: Vec2[];
  objectPoints: Vec3[];
  /** File name or frame label, echoed in results. */
  name?: string;
  /** Measured dot areas, px² (from findCircleGrid), used to estimate the printed dot size for the bias correction. */
  dotAreasPx?: number[];
}

export interface CalibrateOptions {
  /** Keep k3 = 0 (use for narrow lenses when k3 is poorly determined); default false. */
  fixK3: boolean;
  /** Keep p1 = p2 = 0; default false. */
  zeroTangent: boolean;
  /** A view is an outlier when its error exceeds this × the median view error (and 0.1 px); default 3. */
  outlierFactor: number;
  /** A view is an outlier when its error exceeds this many px; default 1. */
  maxViewErrorPx: number;
  /** Fewest views to calibrate from (after dropping outliers); default 5. */
  minViews: number;
  /**
   * Printed dot diameter, m, for the perspective-bias correction of dot centres (the centroid of a tilted circle's
   * image is not the image of its centre): a number, 0 = no correction, or 'auto' (default) = estimated from the
   * views' `dotAreasPx` (no correction when they are missing).
   */
  dotDiameterM: number | 'auto';
}

export const defaultCalibrateOptions: CalibrateOptions = {
  fixK3: false,
  zeroTangent: false,
  outlierFactor: 3,
  maxViewErrorPx: 1,
  minViews: 5,
  dotDiameterM: 'auto',
};

export interface StdDeviations {
  fx: number;
  fy: number;
  cx: number;
  cy: number;
  k1: number;
  k2: number;
  p1: number;
  p2: number;
  k3: number;
}

export interface CalibratedView {
  /** Index in the input list. */
  index: number;
  name?: string;
  /** RMS reprojection error of this view, px. */
  errorPx: number;
  /** Rodrigues rotation and translation (m) of the grid in the camera frame. */
  rvec: Vec3;
  tvec: Vec3;
}

export interface CalibrationResult {
  camera: CameraModel;
  /** RMS reprojection error over all points of the used views, px. */
  rms: number;
  /** Standard deviations of the intrinsics (OpenCV stdDeviationsIntrinsics). */
  std: StdDeviations;
  views: CalibratedView[];
  /** Dot diameter used for the centroid bias correction, m (0 = none). */
  dotDiameterM: number;
  /** Views left out as outliers, with their error from the first solve. */
  dropped: { index: number; name?: string; errorPx: number; reason: string }[];
  timingsMs: { solve: number; total: number };
}

function check(o: CalibrateOptions): CalibrateOptions {
  if (!(o.outlierFactor > 1)) throw new Error(`outlierFactor: expected a number > 1, got ${o.outlierFactor}`);
  if (!(o.maxViewErrorPx > 0)) throw new Error(`maxViewErrorPx: expected a positive number of pixels, got ${o.maxViewErrorPx}`);
  if (!(Number.isInteger(o.minViews) && o.minViews >= 3)) throw new Error(`minViews: expected an integer >= 3, got ${o.minViews}`);
  if (o.dotDiameterM !== 'auto' && !(o.dotDiameterM >= 0))
    throw new Error(`dotDiameterM: expected a non-negative diameter in metres, got ${o.dotDiameterM}`);
  return o;
}

const perf = (globalThis as { performance?: { now(): number } }).performance;
const now = () => (perf ? perf.now() : Date.now());

/**
 * Calibrates a camera from grid views with opencv.js `calibrateCameraExtended` (OpenCV 5-coefficient model),
 * corrects the dot centres for the perspective bias of circle centroids (when the dot diameter is given or
 * estimated) and solves again, then drops outlier views (error > outlierFactor × median and 0.1 px, or
 * > maxViewErrorPx) and solves again. Throws when fewer than `minViews` views remain.
 */
export async function calibrateCamera(
  views: CalibrationView[],
  width: number,
  height: number,
  options: Partial<CalibrateOptions> = {},
): Promise<CalibrationResult> {
  const o = check({ ...defaultCalibrateOptions, ...options });
  if (!Number.isInteger(width) || width < 8 || !Number.isInteger(height) || height < 8)
    throw new Error(`width/height: expected integer image sizes >= 8, got ${width}x${height}`);
  if (!Array.isArray(views)) throw new Error('views: expected an array of {imagePoints, objectPoints}');
  views.forEach((v, k) => {
    if (
      !v ||
      !Array.isArray(v.imagePoints) ||
      !Array.isArray(v.objectPoints) ||
      v.imagePoints.length !== v.objectPoints.length ||
      v.imagePoints.length < 4
    ) {
      throw new Error(`views[${k}]: expected imagePoints and objectPoints of the same length >= 4`);
    }
  });
  if (views.length < o.minViews)
    throw new Error(
      `too few good views: ${views.length}, need at least ${o.minViews} — take more pictures of the sheet from different angles`,
    );
  const t0 = now();
  const cv = await loadOpenCV();
  const tStart = now();
  let idx = views.map((_, k) => k);
  let sol = solve(cv, views, idx, width, height, o, null, 12);
  // The centroid bias is systematic, so it is removed before outliers are judged.
  let pts: CalibrationView[] = views;
  const dotDiameterM = o.dotDiameterM === 'auto' ? estimateDotDiameterM(views, idx, sol) : o.dotDiameterM;
  if (dotDiameterM > 0) {
    // One correction pass: the bias depends only weakly on the parameters it is computed from.
    pts = views.map((v, k) => {
      const { bias } = circleCentreBias(sol.camera, sol.rvecs[k], sol.tvecs[k], v.objectPoints, dotDiameterM / 2);
      return { ...v, imagePoints: v.imagePoints.map((p, i) => [p[0] - bias[i][0], p[1] - bias[i][1]] as Vec2) };
    });
    sol = solve(cv, pts, idx, width, height, o, sol.camera, 6);
  }
  const dropped: CalibrationResult['dropped'] = [];
  for (let round = 0; round < 2; round++) {
    const med = medianOf(sol.perView);
    const limit = Math.max(o.outlierFactor * med, 0.1);
    const bad = idx.filter((_, k) => sol.perView[k] > limit || sol.perView[k] > o.maxViewErrorPx);
    if (!bad.length || idx.length - bad.length < o.minViews) break;
    for (const b of bad) {
      const e = sol.perView[idx.indexOf(b)];
      dropped.push({
        index: b,
        name: views[b].name,
        errorPx: e,
        reason: `reprojection error ${e.toFixed(3)} px is an outlier (median ${med.toFixed(3)} px) — the view may be blurred or the sheet bent`,
      });
    }
    idx = idx.filter((k) => !bad.includes(k));
    sol = solve(cv, pts, idx, width, height, o, sol.camera, 6);
  }
  const tEnd = now();
  return {
    camera: sol.camera,
    rms: sol.rms,
    std: sol.std,
    views: idx.map((k, m) => ({ index: k, name: views[k].name, errorPx: sol.perView[m], rvec: sol.rvecs[m], tvec: sol.tvecs[m] })),
    dotDiameterM,
    dropped,
    timingsMs: { solve: tEnd - tStart, total: tEnd - t0 },
  };
}

/** Median over all dots of sqrt(measured area / predicted area of a 1 m dot): the printed dot diameter, m. */
function estimateDotDiameterM(views: CalibrationView[], idx: number[], sol: Solution): number {
  const est: number[] = [];
  idx.forEach((k, m) => {
    const v = views[k];
    if (!v.dotAreasPx || v.dotAreasPx.length !== v.objectPoints.length) return;
    const { areaPx } = circleCentreBias(sol.camera, sol.rvecs[m], sol.tvecs[m], v.objectPoints, 0.001);
    v.dotAreasPx.forEach((a, i) => {
      if (a > 0 && areaPx[i] > 0) est.push(0.002 * Math.sqrt(a / areaPx[i]));
    });
  });
  return est.length ? medianOf(est) : 0;
}

function medianOf(a: number[]): number {
  const s = [...a].sort((x, y) => x - y);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
}

interface Solution {
  camera: CameraModel;
  rms: number;
  perView: number[];
  rvecs: Vec3[];
  tvecs: Vec3[];
  std: StdDeviations;
}

function solve(
  cv: OpenCV,
  views: CalibrationView[],
  idx: number[],
  width: number,
  height: number,
  o: CalibrateOptions,
  guess: CameraModel | null,
  maxIterations: number,
): Solution {
  const mats: { delete(): void }[] = [];
  const keep = <T extends { delete(): void }>(m: T): T => {
    mats.push(m);
    return m;
  };
  try {
    const objectPoints = keep(new cv.MatVector());
    const imagePoints = keep(new cv.MatVector());
    for (const k of idx) {
      const v = views[k];
      const obj = keep(cv.matFromArray(v.objectPoints.length, 1, cv.CV_32FC3, v.objectPoints.flat()));
      const img = keep(cv.matFromArray(v.imagePoints.length, 1, cv.CV_32FC2, v.imagePoints.flat()));
      objectPoints.push_back(obj);
      imagePoints.push_back(img);
    }
    let flags = 0;
    const K = keep(cv.Mat.eye(3, 3, cv.CV_64F));
    const dist = keep(cv.Mat.zeros(5, 1, cv.CV_64F));
    if (guess) {
      K.data64F.set([guess.fx, 0, guess.cx, 0, guess.fy, guess.cy, 0, 0, 1]);
      dist.data64F.set([guess.k1, guess.k2, guess.p1, guess.p2, guess.k3]);
      flags |= cv.CALIB_USE_INTRINSIC_GUESS;
    }
    if (o.fixK3) flags |= cv.CALIB_FIX_K3;
    if (o.zeroTangent) flags |= cv.CALIB_ZERO_TANGENT_DIST;
    const rvecs = keep(new cv.MatVector()),
      tvecs = keep(new cv.MatVector());
    const stdIn = keep(new cv.Mat()),
      stdEx = keep(new cv.Mat()),
      perView = keep(new cv.Mat());
    const criteria = new cv.TermCriteria(cv.TermCriteria_COUNT + cv.TermCriteria_EPS, maxIterations, 1e-10);
    let rms: number;
    try {
      rms = cv.calibrateCameraExtended(
        objectPoints,
        imagePoints,
        new cv.Size(width, height),
        K,
        dist,
        rvecs,
        tvecs,
        stdIn,
        stdEx,
        perView,
        flags,
        criteria,
      );
    } catch (e) {
      throw new Error(`calibration failed in OpenCV: ${describeCvError(cv, e)} — check that the views show the grid from varied angles`);
    }
    const k = K.data64F,
      d = dist.data64F,
      s = stdIn.data64F;
    const vec3 = (m: { data64F: Float64Array; data32F: Float32Array; type(): number }): Vec3 => {
      const a = m.type() === cv.CV_64F ? m.data64F : m.data32F;
      return [a[0], a[1], a[2]];
    };
    const rv: Vec3[] = [],
      tv: Vec3[] = [];
    for (let m = 0; m < idx.length; m++) {
      const r = rvecs.get(m),
        t = tvecs.get(m);
      rv.push(vec3(r));
      tv.push(vec3(t));
      r.delete();
      t.delete();
    }
    const camera: CameraModel = { width, height, fx: k[0], fy: k[4], cx: k[2], cy: k[5], k1: d[0], k2: d[1], p1: d[2], p2: d[3], k3: d[4] };
    for (const [f, v] of Object.entries(camera))
      if (!Number.isFinite(v))
        throw new Error(`calibration failed: ${f} is not finite — the views are too similar; tilt the sheet more between shots`);
    return {
      camera,
      rms,
      perView: Array.from(perView.data64F as Float64Array),
      rvecs: rv,
      tvecs: tv,
      std: { fx: s[0], fy: s[1], cx: s[2], cy: s[3], k1: s[4], k2: s[5], p1: s[6], p2: s[7], k3: s[8] },
    };
  } finally {
    for (const m of mats) m.delete();
  }
}

function describeCvError(cv: OpenCV, e: unknown): string {
  if (typeof e === 'number' && typeof cv.exceptionFromPtr === 'function') {
    try {
      return String(cv.exceptionFromPtr(e).msg);
    } catch {
      /* fall through */
    }
  }
  return e instanceof Error ? e.message : String(e);
}
