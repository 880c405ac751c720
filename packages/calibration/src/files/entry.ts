// One calibration as the file readers return it: the camera model plus whatever quality the file carried.
import type { CameraModel } from '../types.ts';

/** The formats the readers and writers know (see README "Calibration files"). */
export const CALIBRATION_FORMATS = ['json', 'opencv-yaml', 'opencv-xml', 'ros-yaml'] as const;
export type CalibrationFormat = (typeof CALIBRATION_FORMATS)[number];

/** A calibration read from any format: the 11 numbers, then what the file said about its quality (all optional). */
export interface CalibrationEntry extends CameraModel {
  /** RMS reprojection error, px (OpenCV `avg_reprojection_error`); absent when the file does not say. */
  rms?: number;
  /** Views used: a count (OpenCV `nr_of_frames`) or the per-view list `npm run calibrate` writes. */
  views?: number | { image: string; errorPx: number }[];
  /** When it was made, ISO 8601 (OpenCV `calibration_time` when it parses as a date). */
  createdAt?: string;
  /** Images not used and why. */
  rejected?: { image: string; reason: string }[];
  /** Standard deviations of the intrinsics. */
  std?: { fx: number; fy: number; cx: number; cy: number; k1: number; k2: number; p1: number; p2: number; k3: number };
  /** Grid used. */
  grid?: { cols: number; rows: number; spacingM: number };
  /** ROS `camera_name`. */
  cameraName?: string;
}

export const CAMERA_KEYS = ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const;

export function fail(where: string, msg: string): never {
  throw new Error(`${where}: ${msg}`);
}

/** Checks the 11 numbers of a camera model; `where` prefixes every error (e.g. `calibration[1]`). */
export function checkCamera(c: Record<string, unknown>, where: string): CameraModel {
  for (const k of CAMERA_KEYS) {
    const v = c[k];
    if (typeof v !== 'number' || !Number.isFinite(v))
      fail(`${where}.${k}`, `expected a finite number, got ${JSON.stringify(v) ?? 'nothing'}`);
  }
  const n = c as unknown as CameraModel;
  for (const k of ['width', 'height'] as const)
    if (!Number.isInteger(n[k]) || n[k] < 8 || n[k] > 16384)
      fail(`${where}.${k}`, `expected an integer image size in 8..16384 px, got ${n[k]}`);
  for (const k of ['fx', 'fy'] as const)
    if (!(n[k] > 0) || n[k] > 1e6) fail(`${where}.${k}`, `expected a positive focal length in px (at most 1e6), got ${n[k]}`);
  if (n.cx < 0 || n.cx > n.width) fail(`${where}.cx`, `expected a principal point inside the image (0..${n.width} px), got ${n.cx}`);
  if (n.cy < 0 || n.cy > n.height) fail(`${where}.cy`, `expected a principal point inside the image (0..${n.height} px), got ${n.cy}`);
  const limits = { k1: 100, k2: 1000, p1: 1, p2: 1, k3: 10000 } as const;
  for (const [k, lim] of Object.entries(limits)) {
    const v = n[k as keyof typeof limits];
    if (Math.abs(v) > lim) fail(`${where}.${k}`, `expected a distortion coefficient within ±${lim}, got ${v}`);
  }
  return { width: n.width, height: n.height, fx: n.fx, fy: n.fy, cx: n.cx, cy: n.cy, k1: n.k1, k2: n.k2, p1: n.p1, p2: n.p2, k3: n.k3 };
}

/** `k1 k2 p1 p2 [k3 [k4 k5 k6 …]]` → the five we use; more terms than k3 must be zero (the rational model is not supported). */
export function fiveCoefficients(d: number[], where: string): Pick<CameraModel, 'k1' | 'k2' | 'p1' | 'p2' | 'k3'> {
  if (d.length !== 0 && d.length !== 4 && d.length !== 5 && d.length !== 8 && d.length !== 12 && d.length !== 14) {
    fail(where, `expected 4, 5, 8, 12 or 14 distortion coefficients (k1 k2 p1 p2 k3 …), got ${d.length}`);
  }
  const extra = d
    .slice(5)
    .map((v, i) => [v, i] as const)
    .filter(([v]) => v !== 0);
  if (extra.length)
    fail(
      where,
      `coefficients beyond k3 (the rational/thin-prism/tilted models) must be 0, got ${extra.map(([v, i]) => `#${i + 6} = ${v}`).join(', ')}: only k1 k2 p1 p2 k3 are supported`,
    );
  return { k1: d[0] ?? 0, k2: d[1] ?? 0, p1: d[2] ?? 0, p2: d[3] ?? 0, k3: d[4] ?? 0 };
}

/** fx, fy, cx, cy from a row-major 3×3 K; a skew or a last row other than (0 0 1) is refused. */
export function fromK(k: number[], where: string): Pick<CameraModel, 'fx' | 'fy' | 'cx' | 'cy'> {
  if (k.length !== 9) fail(where, `expected a 3x3 camera matrix (9 numbers), got ${k.length}`);
  if (Math.abs(k[1]) > 1e-9 * Math.abs(k[0])) fail(where, `a skew of ${k[1]} (K[0][1]) is not supported; expected 0`);
  if (k[3] !== 0 || k[6] !== 0 || k[7] !== 0 || Math.abs(k[8] - 1) > 1e-12)
    fail(where, `expected K = [fx 0 cx; 0 fy cy; 0 0 1], got ${JSON.stringify(k)}`);
  return { fx: k[0], fy: k[4], cx: k[2], cy: k[5] };
}

export const kOf = (c: CameraModel) => [c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1];
export const dOf = (c: CameraModel) => [c.k1, c.k2, c.p1, c.p2, c.k3];

/**
 * A number as a YAML/XML float every reader takes: shortest round-trip digits, a point in the mantissa and a signed
 * exponent (PyYAML, which ROS uses, reads `1e-05` as a string but `1.0e-05` as a float).
 */
export function num(v: number): string {
  const s = String(v);
  const m = /^(-?\d+)(\.\d+)?e([+-]?)(\d+)$/.exec(s);
  if (m) return `${m[1]}${m[2] ?? '.0'}e${m[3] || '+'}${m[4]}`;
  return Number.isInteger(v) ? `${s}.0` : s;
}
