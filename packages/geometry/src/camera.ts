// OpenCV pinhole camera with 5-coefficient distortion: projection, distortion and its iterative inverse.
import type { CameraModel, Vec2, Vec3 } from './types.ts';

const FIELDS = ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const;

/** A distortion-free camera of focal length `fPx` with the principal point at the image centre: the stand-in for an uncalibrated camera. */
export function idealCamera(width: number, height: number, fPx: number): CameraModel {
  return { width, height, fx: fPx, fy: fPx, cx: (width - 1) / 2, cy: (height - 1) / 2, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0 };
}

/** Horizontal field of view assumed for a phone camera without a calibration, degrees (typical rear cameras: 60-70). */
export const DEFAULT_HFOV_DEG = 60;

/**
 * The stand-in lens for a camera without a calibration (the phone locates targets with it, the dashboard and the hub's
 * scene draw its footprint with it, tools use it for images without a calibration): no distortion, principal point at
 * the centre, `hfovDeg` horizontal field of view.
 */
export function defaultCameraModel(width: number, height: number, hfovDeg = DEFAULT_HFOV_DEG): CameraModel {
  if (!(hfovDeg > 1 && hfovDeg < 179)) throw new Error(`hfovDeg must be in (1, 179) degrees, got ${hfovDeg}`);
  return idealCamera(width, height, width / 2 / Math.tan((hfovDeg * Math.PI) / 360));
}

/** Checks every field of a camera model and returns it unchanged; throws an Error naming the first bad field. */
export function validateCamera(c: CameraModel): CameraModel {
  if (c === null || typeof c !== 'object') {
    throw new Error(`camera must be an object with fields ${FIELDS.join(', ')} (got ${c === null ? 'null' : typeof c})`);
  }
  for (const f of FIELDS) {
    const v = (c as unknown as Record<string, unknown>)[f];
    if (typeof v !== 'number' || !Number.isFinite(v)) {
      throw new Error(`camera.${f} must be a finite number (got ${v === undefined ? 'undefined' : JSON.stringify(v)})`);
    }
  }
  for (const f of ['width', 'height'] as const) {
    if (!Number.isInteger(c[f]) || c[f] < 1) throw new Error(`camera.${f} must be an integer >= 1 pixel (got ${c[f]})`);
  }
  for (const f of ['fx', 'fy'] as const) {
    if (!(c[f] > 0)) throw new Error(`camera.${f} must be > 0 pixels (got ${c[f]})`);
  }
  if (c.cx < -c.width || c.cx > 2 * c.width)
    throw new Error(`camera.cx must be in [-width, 2·width] = [${-c.width}, ${2 * c.width}] pixels (got ${c.cx})`);
  if (c.cy < -c.height || c.cy > 2 * c.height)
    throw new Error(`camera.cy must be in [-height, 2·height] = [${-c.height}, ${2 * c.height}] pixels (got ${c.cy})`);
  return c;
}

/** Applies the OpenCV distortion to normalized image coordinates (x = X/Z, y = Y/Z); returns distorted normalized (xd, yd). */
export function distortNormalized(cam: CameraModel, x: number, y: number): Vec2 {
  const r2 = x * x + y * y;
  const radial = 1 + r2 * (cam.k1 + r2 * (cam.k2 + r2 * cam.k3));
  return [x * radial + 2 * cam.p1 * x * y + cam.p2 * (r2 + 2 * x * x), y * radial + cam.p1 * (r2 + 2 * y * y) + 2 * cam.p2 * x * y];
}

const scratch = new Float64Array(6);

/** Writes the distorted normalized point and the 2x2 Jacobian ∂(xd, yd)/∂(x, y) into out: [xd, yd, j00, j01, j10, j11]. */
function distortWithJacobian(cam: CameraModel, x: number, y: number, out: Float64Array): void {
  const { k1, k2, k3, p1, p2 } = cam;
  const r2 = x * x + y * y;
  const radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const dRadial = k1 + r2 * (2 * k2 + 3 * k3 * r2); // d radial / d r2
  out[0] = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  out[1] = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  out[2] = radial + 2 * x * x * dRadial + 2 * p1 * y + 6 * p2 * x;
  out[3] = 2 * x * y * dRadial + 2 * p1 * x + 2 * p2 * y;
  out[4] = out[3];
  out[5] = radial + 2 * y * y * dRadial + 6 * p1 * y + 2 * p2 * x;
}

/** Projects a point in the camera optical frame (x right, y down, z forward, metres) to a distorted pixel (u, v). */
export function projectPoint(cam: CameraModel, pCam: Vec3): Vec2 {
  const z = pCam[2];
  if (!(z > 0)) throw new Error(`projectPoint: the point must be in front of the camera (z > 0, got z = ${z})`);
  const [xd, yd] = distortNormalized(cam, pCam[0] / z, pCam[1] / z);
  return [cam.fx * xd + cam.cx, cam.fy * yd + cam.cy];
}

/** Normalized (undistorted) image coordinates to a distorted pixel. */
export function normalizedToPixel(cam: CameraModel, x: number, y: number): Vec2 {
  const [xd, yd] = distortNormalized(cam, x, y);
  return [cam.fx * xd + cam.cx, cam.fy * yd + cam.cy];
}

/**
 * Inverts the distortion: distorted pixel (u, v) → normalized undistorted (x, y), the ray (x, y, 1).
 * Newton iteration on the analytic Jacobian with step halving, converged to < 1e-9 px reprojection error
 * wherever the distortion is invertible. Where the model folds over (no preimage within 1e-3 px) it returns
 * [NaN, NaN]; where it has two preimages it returns the one reached from the distorted point (the inner branch).
 */
export function undistortPixel(cam: CameraModel, u: number, v: number): Vec2 {
  const xd = (u - cam.cx) / cam.fx;
  const yd = (v - cam.cy) / cam.fy;
  if (cam.k1 === 0 && cam.k2 === 0 && cam.k3 === 0 && cam.p1 === 0 && cam.p2 === 0) return [xd, yd];
  const tolPx2 = 1e-24; // (1e-12 px)²
  const r = scratch;
  let x = xd;
  let y = yd;
  distortWithJacobian(cam, x, y, r);
  let rx = r[0] - xd;
  let ry = r[1] - yd;
  let j00 = r[2],
    j01 = r[3],
    j10 = r[4],
    j11 = r[5];
  let err2 = (rx * cam.fx) ** 2 + (ry * cam.fy) ** 2;
  for (let iter = 0; iter < 60 && err2 > tolPx2; iter++) {
    const det = j00 * j11 - j01 * j10;
    let sx: number;
    let sy: number;
    if (Math.abs(det) > 1e-12) {
      sx = -(j11 * rx - j01 * ry) / det;
      sy = -(-j10 * rx + j00 * ry) / det;
    } else {
      sx = -rx; // Jacobian singular: fall back to a fixed-point step.
      sy = -ry;
    }
    let step = 1;
    let accepted = false;
    for (let h = 0; h < 30; h++) {
      const nx = x + step * sx;
      const ny = y + step * sy;
      distortWithJacobian(cam, nx, ny, r);
      const nrx = r[0] - xd;
      const nry = r[1] - yd;
      const nErr2 = (nrx * cam.fx) ** 2 + (nry * cam.fy) ** 2;
      if (nErr2 < err2) {
        x = nx;
        y = ny;
        rx = nrx;
        ry = nry;
        j00 = r[2];
        j01 = r[3];
        j10 = r[4];
        j11 = r[5];
        err2 = nErr2;
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) break;
  }
  // No preimage (beyond a fold of the radial polynomial): report it instead of a wrong ray.
  if (!(err2 <= 1e-6)) return [NaN, NaN];
  return [x, y];
}

/** Distorted pixel → undistorted pixel of the same camera without distortion (same fx, fy, cx, cy). */
export function undistortPixelToPixel(cam: CameraModel, u: number, v: number): Vec2 {
  const [x, y] = undistortPixel(cam, u, v);
  return [cam.fx * x + cam.cx, cam.fy * y + cam.cy];
}

/** The eleven fields of a camera model, without whatever else an object that has them carries (rms, views, dates). */
export function cameraModelOf(c: CameraModel): CameraModel {
  const { width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3 } = c;
  return { width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3 };
}
