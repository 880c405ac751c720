import type { CameraModel } from './types.ts';

/** The sideloadable calibration file: CameraModel first (what `npm run detect -- --calib` reads), then quality. */
export interface CalibrationFile extends CameraModel {
  /** RMS reprojection error, px. */
  rms: number;
  /** Views used, with their RMS error, px. */
  views: { image: string; errorPx: number }[];
  /** Images not used and why. */
  rejected: { image: string; reason: string }[];
  /** Standard deviations of the intrinsics (optional). */
  std?: { fx: number; fy: number; cx: number; cy: number; k1: number; k2: number; p1: number; p2: number; k3: number };
  /** Grid used (optional). */
  grid?: { cols: number; rows: number; spacingM: number };
}

const CAMERA_KEYS = ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const;

/** Serialises with a fixed key order: width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3, rms, views, rejected, then std, grid. */
export function calibrationToJSON(c: CalibrationFile | CalibrationFile[], indent = 2): string {
  const ordered = (x: CalibrationFile) => {
    const o: Record<string, unknown> = {};
    for (const k of CAMERA_KEYS) o[k] = x[k];
    o.rms = x.rms;
    o.views = (x.views ?? []).map((v) => ({ image: v.image, errorPx: v.errorPx }));
    o.rejected = (x.rejected ?? []).map((r) => ({ image: r.image, reason: r.reason }));
    if (x.std) o.std = x.std;
    if (x.grid) o.grid = x.grid;
    return o;
  };
  return JSON.stringify(Array.isArray(c) ? c.map(ordered) : ordered(c), null, indent) + '\n';
}

function fail(path: string, msg: string): never { throw new Error(`calibration${path}: ${msg}`); }

function parseOne(x: unknown, path: string): CalibrationFile {
  if (x === null || typeof x !== 'object' || Array.isArray(x)) fail(path, 'expected an object {width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3, ...}');
  const o = x as Record<string, unknown>;
  for (const k of CAMERA_KEYS) {
    const v = o[k];
    if (typeof v !== 'number' || !Number.isFinite(v)) fail(`${path}.${k}`, `expected a finite number, got ${JSON.stringify(v)}`);
  }
  const n = o as unknown as CameraModel;
  for (const k of ['width', 'height'] as const) if (!Number.isInteger(n[k]) || n[k] < 8 || n[k] > 16384) fail(`${path}.${k}`, `expected an integer image size in 8..16384 px, got ${n[k]}`);
  for (const k of ['fx', 'fy'] as const) if (!(n[k] > 0)) fail(`${path}.${k}`, `expected a positive focal length in px, got ${n[k]}`);
  if (n.cx < 0 || n.cx > n.width) fail(`${path}.cx`, `expected a principal point inside the image (0..${n.width} px), got ${n.cx}`);
  if (n.cy < 0 || n.cy > n.height) fail(`${path}.cy`, `expected a principal point inside the image (0..${n.height} px), got ${n.cy}`);
  let rms = 0;
  if (o.rms !== undefined) {
    if (typeof o.rms !== 'number' || !(o.rms >= 0)) fail(`${path}.rms`, `expected a non-negative number of px, got ${JSON.stringify(o.rms)}`);
    rms = o.rms;
  }
  const views: CalibrationFile['views'] = [];
  if (o.views !== undefined) {
    if (!Array.isArray(o.views)) fail(`${path}.views`, 'expected a list of {image, errorPx}');
    o.views.forEach((v, i) => {
      const e = v as Record<string, unknown>;
      if (!e || typeof e !== 'object' || typeof e.image !== 'string' || typeof e.errorPx !== 'number') fail(`${path}.views[${i}]`, 'expected {image: string, errorPx: number}');
      views.push({ image: e.image, errorPx: e.errorPx });
    });
  }
  const rejected: CalibrationFile['rejected'] = [];
  if (o.rejected !== undefined) {
    if (!Array.isArray(o.rejected)) fail(`${path}.rejected`, 'expected a list of {image, reason}');
    o.rejected.forEach((v, i) => {
      const e = v as Record<string, unknown>;
      if (!e || typeof e !== 'object' || typeof e.image !== 'string' || typeof e.reason !== 'string') fail(`${path}.rejected[${i}]`, 'expected {image: string, reason: string}');
      rejected.push({ image: e.image, reason: e.reason });
    });
  }
  const out: CalibrationFile = { width: n.width, height: n.height, fx: n.fx, fy: n.fy, cx: n.cx, cy: n.cy, k1: n.k1, k2: n.k2, p1: n.p1, p2: n.p2, k3: n.k3, rms, views, rejected };
  if (o.std !== undefined) {
    const s = o.std as Record<string, unknown>;
    if (!s || typeof s !== 'object') fail(`${path}.std`, 'expected an object of standard deviations');
    for (const k of ['fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3']) if (typeof s[k] !== 'number') fail(`${path}.std.${k}`, `expected a number, got ${JSON.stringify(s[k])}`);
    out.std = s as unknown as CalibrationFile['std'];
  }
  if (o.grid !== undefined) out.grid = o.grid as CalibrationFile['grid'];
  return out;
}

/**
 * Parses a calibration exported by `calibrationToJSON` / `npm run calibrate` (a JSON object or a list of them, one
 * per resolution). With `resolution`, picks the entry of that size from a list. Errors name the bad field.
 */
export function parseCalibrationJSON(text: string | unknown, resolution?: { width: number; height: number }): CalibrationFile {
  let x: unknown = text;
  if (typeof text === 'string') {
    try { x = JSON.parse(text); } catch (e) { throw new Error(`calibration: not valid JSON (${(e as Error).message})`); }
  }
  if (Array.isArray(x)) {
    const all = x.map((e, i) => parseOne(e, `[${i}]`));
    if (!all.length) throw new Error('calibration: the list is empty');
    if (resolution) {
      const m = all.find((c) => c.width === resolution.width && c.height === resolution.height);
      if (!m) throw new Error(`calibration: no entry for ${resolution.width}x${resolution.height} (have ${all.map((c) => `${c.width}x${c.height}`).join(', ')})`);
      return m;
    }
    if (all.length > 1) throw new Error(`calibration: the file holds ${all.length} calibrations (${all.map((c) => `${c.width}x${c.height}`).join(', ')}); pass the resolution to pick one`);
    return all[0];
  }
  const c = parseOne(x, '');
  if (resolution && (c.width !== resolution.width || c.height !== resolution.height)) {
    throw new Error(`calibration: it is for ${c.width}x${c.height}, not ${resolution.width}x${resolution.height}`);
  }
  return c;
}

/** Parses every entry of a calibration file (object or list). */
export function parseCalibrationList(text: string | unknown): CalibrationFile[] {
  let x: unknown = text;
  if (typeof text === 'string') {
    try { x = JSON.parse(text); } catch (e) { throw new Error(`calibration: not valid JSON (${(e as Error).message})`); }
  }
  return Array.isArray(x) ? x.map((e, i) => parseOne(e, `[${i}]`)) : [parseOne(x, '')];
}

/** Builds the exportable file from a calibration result; `rejected` lists images not used (dropped outliers are added). */
export function calibrationFileFromResult(
  r: { camera: CameraModel; rms: number; views: { index: number; name?: string; errorPx: number }[]; dropped: { index: number; name?: string; reason: string }[]; std: CalibrationFile['std'] },
  rejected: { image: string; reason: string }[] = [],
  grid?: CalibrationFile['grid'],
): CalibrationFile {
  return {
    ...r.camera, rms: r.rms,
    views: r.views.map((v) => ({ image: v.name ?? `view ${v.index}`, errorPx: v.errorPx })),
    rejected: [...rejected, ...r.dropped.map((d) => ({ image: d.name ?? `view ${d.index}`, reason: d.reason }))],
    std: r.std, grid,
  };
}
