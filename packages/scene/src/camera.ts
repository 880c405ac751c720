import type { CameraModel, Vec2, Vec3 } from './types.ts';

const CAMERA_FIELDS = ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const;

/** Throws an Error naming the bad field; returns the camera unchanged. */
export function validateCamera(camera: CameraModel): CameraModel {
  if (camera === null || typeof camera !== 'object')
    throw new Error('camera: expected an object {width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3}');
  for (const f of CAMERA_FIELDS) {
    const v = camera[f];
    if (typeof v !== 'number' || !Number.isFinite(v)) throw new Error(`camera.${f}: expected a finite number, got ${String(v)}`);
  }
  for (const f of ['width', 'height'] as const) {
    if (!Number.isInteger(camera[f]) || camera[f] < 2 || camera[f] > 16384)
      throw new Error(`camera.${f}: expected an integer in 2..16384, got ${camera[f]}`);
  }
  if (camera.fx <= 0 || camera.fy <= 0) throw new Error(`camera.fx/fy: expected > 0, got ${camera.fx}, ${camera.fy}`);
  return camera;
}

/** A distortion-free camera with horizontal field of view `hfovDeg` (default 60) and the principal point at the image centre. */
export function makeCamera(width: number, height: number, opts: Partial<CameraModel> & { hfovDeg?: number } = {}): CameraModel {
  const hfov = ((opts.hfovDeg ?? 60) * Math.PI) / 180;
  const f = width / 2 / Math.tan(hfov / 2);
  return validateCamera({
    width,
    height,
    fx: opts.fx ?? f,
    fy: opts.fy ?? opts.fx ?? f,
    cx: opts.cx ?? (width - 1) / 2,
    cy: opts.cy ?? (height - 1) / 2,
    k1: opts.k1 ?? 0,
    k2: opts.k2 ?? 0,
    p1: opts.p1 ?? 0,
    p2: opts.p2 ?? 0,
    k3: opts.k3 ?? 0,
  });
}

/** OpenCV forward distortion of normalized coordinates (x, y) = (X/Z, Y/Z). */
export function distortNormalized(cam: CameraModel, x: number, y: number): Vec2 {
  const r2 = x * x + y * y;
  const radial = 1 + r2 * (cam.k1 + r2 * (cam.k2 + r2 * cam.k3));
  return [x * radial + 2 * cam.p1 * x * y + cam.p2 * (r2 + 2 * x * x), y * radial + cam.p1 * (r2 + 2 * y * y) + 2 * cam.p2 * x * y];
}

/** Camera-frame point → distorted pixel; [NaN, NaN] when the point is not in front of the camera. */
export function projectPoint(cam: CameraModel, p: Vec3): Vec2 {
  if (!(p[2] > 1e-12)) return [NaN, NaN];
  const [xd, yd] = distortNormalized(cam, p[0] / p[2], p[1] / p[2]);
  return [cam.fx * xd + cam.cx, cam.fy * yd + cam.cy];
}

/**
 * Inverse distortion by damped Newton iteration, starting from (x0, y0) (default: the distorted point).
 * Returns normalized (x, y) with z = 1, or [NaN, NaN] if the pixel lies beyond the fold of the distortion model.
 */
export function undistortNormalized(cam: CameraModel, xd: number, yd: number, x0 = xd, y0 = yd): Vec2 {
  const { k1, k2, k3, p1, p2 } = cam;
  if (k1 === 0 && k2 === 0 && k3 === 0 && p1 === 0 && p2 === 0) return [xd, yd];
  let x = x0,
    y = y0;
  for (let it = 0; it < 60; it++) {
    const r2 = x * x + y * y;
    const radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const dR = k1 + r2 * (2 * k2 + 3 * k3 * r2);
    const fx = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) - xd;
    const fy = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y - yd;
    const a = radial + 2 * x * x * dR + 2 * p1 * y + 6 * p2 * x;
    const b = 2 * x * y * dR + 2 * p1 * x + 2 * p2 * y;
    const c = 2 * x * y * dR + 2 * p1 * x + 2 * p2 * y;
    const d = radial + 2 * y * y * dR + 6 * p1 * y + 2 * p2 * x;
    const det = a * d - b * c;
    if (!(det > 1e-9)) return [NaN, NaN];
    const sx = (d * fx - b * fy) / det,
      sy = (a * fy - c * fx) / det;
    x -= sx;
    y -= sy;
    if (Math.abs(sx) + Math.abs(sy) < 1e-14) break;
  }
  const [cx, cy] = distortNormalized(cam, x, y);
  if (Math.abs(cx - xd) + Math.abs(cy - yd) > 1e-10) return [NaN, NaN];
  // Reject solutions on the far side of the fold (Jacobian no longer positive).
  const r2 = x * x + y * y;
  const radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const dR = k1 + r2 * (2 * k2 + 3 * k3 * r2);
  if (!(radial + 2 * r2 * dR > 0)) return [NaN, NaN];
  return [x, y];
}

/** Distorted pixel → normalized undistorted ray (x, y, 1); [NaN, NaN] when outside the model's valid region. */
export function undistortPixel(cam: CameraModel, u: number, v: number): Vec2 {
  return undistortNormalized(cam, (u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy);
}

/** Largest normalized radius up to which r·radial(r) increases (the radial model is invertible), Infinity if never folds (within r < 10). */
export function maxValidRadius(cam: CameraModel): number {
  const { k1, k2, k3 } = cam;
  for (let r = 0.01; r < 10; r += 0.01) {
    const r2 = r * r;
    if (1 + 3 * k1 * r2 + 5 * k2 * r2 * r2 + 7 * k3 * r2 * r2 * r2 <= 0) return r - 0.01;
  }
  return Infinity;
}

/** Undistorted rays at pixel corners (u = i - 0.5, v = j - 0.5), i in 0..W, j in 0..H, interleaved (x, y); NaN = invalid. */
export interface UndistortionGrid {
  cols: number;
  rows: number;
  xy: Float64Array;
}

const gridCache = new Map<string, UndistortionGrid>();
const GRID_CACHE_SIZE = 4;

/** Cache key of a camera's parameters. */
export function cameraKey(c: CameraModel): string {
  return CAMERA_FIELDS.map((f) => c[f]).join(',');
}

/** Cached per camera (LRU of 4); building it costs one Newton solve per pixel corner (~100 ms at 1080p with distortion). */
export function undistortionGrid(cam: CameraModel): UndistortionGrid {
  const key = cameraKey(cam);
  const hit = gridCache.get(key);
  if (hit) {
    gridCache.delete(key);
    gridCache.set(key, hit);
    return hit;
  }
  const cols = cam.width + 1,
    rows = cam.height + 1;
  const xy = new Float64Array(cols * rows * 2);
  for (let j = 0; j < rows; j++) {
    let px = NaN,
      py = NaN;
    for (let i = 0; i < cols; i++) {
      const xd = (i - 0.5 - cam.cx) / cam.fx,
        yd = (j - 0.5 - cam.cy) / cam.fy;
      let r = Number.isFinite(px) ? undistortNormalized(cam, xd, yd, px, py) : undistortNormalized(cam, xd, yd);
      if (!Number.isFinite(r[0]) && Number.isFinite(px)) r = undistortNormalized(cam, xd, yd);
      px = r[0];
      py = r[1];
      const k = (j * cols + i) * 2;
      xy[k] = px;
      xy[k + 1] = py;
    }
  }
  const grid = { cols, rows, xy };
  gridCache.set(key, grid);
  if (gridCache.size > GRID_CACHE_SIZE) gridCache.delete(gridCache.keys().next().value as string);
  return grid;
}
