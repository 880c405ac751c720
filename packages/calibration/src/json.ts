import { cameraModelOf } from '@roundel/geometry';
import type { CameraModel } from './types.ts';
import { pickCalibration, readCalibrationFile, writeJsonCalibrations, type CalibrationEntry } from './files/index.ts';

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

/** Serialises with a fixed key order: width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3, rms, views, rejected, then std, grid (the one JSON writer, files/). */
export function calibrationToJSON(c: CalibrationFile | CalibrationFile[], indent = 2): string {
  const plain = (x: CalibrationFile): CalibrationFile => {
    const o: CalibrationFile = {
      width: x.width,
      height: x.height,
      fx: x.fx,
      fy: x.fy,
      cx: x.cx,
      cy: x.cy,
      k1: x.k1,
      k2: x.k2,
      p1: x.p1,
      p2: x.p2,
      k3: x.k3,
      rms: x.rms,
      views: (x.views ?? []).map((v) => ({ image: v.image, errorPx: v.errorPx })),
      rejected: (x.rejected ?? []).map((r) => ({ image: r.image, reason: r.reason })),
    };
    if (x.std) o.std = x.std;
    if (x.grid) o.grid = x.grid;
    return o;
  };
  return writeJsonCalibrations(Array.isArray(c) ? c.map(plain) : plain(c), indent);
}

/** The file form of an entry the one reader read (rms 0 and empty lists when the file does not say; a view count gives no list). */
function asFile(e: CalibrationEntry): CalibrationFile {
  const out: CalibrationFile = {
    ...cameraModelOf(e),
    rms: e.rms ?? 0,
    views: Array.isArray(e.views) ? e.views : [],
    rejected: e.rejected ?? [],
  };
  if (e.std) out.std = e.std;
  if (e.grid) out.grid = e.grid;
  return out;
}

const jsonText = (text: string | unknown) => (typeof text === 'string' ? text : JSON.stringify(text));

/**
 * Parses a calibration exported by `calibrationToJSON` / `npm run calibrate` (a JSON object or a list of them, one
 * per resolution) through the one reader (`readCalibrationFile`, JSON only). With `resolution`, picks the entry of
 * that size. Errors name the bad field.
 */
export function parseCalibrationJSON(text: string | unknown, resolution?: { width: number; height: number }): CalibrationFile {
  return asFile(pickCalibration(readCalibrationFile(jsonText(text), 'json').entries, resolution));
}

/** Parses every entry of a calibration file (object or list). */
export function parseCalibrationList(text: string | unknown): CalibrationFile[] {
  return readCalibrationFile(jsonText(text), 'json').entries.map(asFile);
}

/** Builds the exportable file from a calibration result; `rejected` lists images not used (dropped outliers are added). */
export function calibrationFileFromResult(
  r: {
    camera: CameraModel;
    rms: number;
    views: { index: number; name?: string; errorPx: number }[];
    dropped: { index: number; name?: string; reason: string }[];
    std: CalibrationFile['std'];
  },
  rejected: { image: string; reason: string }[] = [],
  grid?: CalibrationFile['grid'],
): CalibrationFile {
  return {
    ...r.camera,
    rms: r.rms,
    views: r.views.map((v) => ({ image: v.name ?? `view ${v.index}`, errorPx: v.errorPx })),
    rejected: [...rejected, ...r.dropped.map((d) => ({ image: d.name ?? `view ${d.index}`, reason: d.reason }))],
    std: r.std,
    grid,
  };
}
