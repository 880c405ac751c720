// Our JSON: one object or a list (one per resolution), the 11 numbers first; the quality fields are optional.
import { CAMERA_KEYS, checkCamera, fail, type CalibrationEntry } from './entry.ts';

function parseEntry(x: unknown, where: string): CalibrationEntry {
  if (x === null || typeof x !== 'object' || Array.isArray(x)) fail(where, `expected an object {${CAMERA_KEYS.join(', ')}, ...}`);
  const o = x as Record<string, unknown>;
  const out: CalibrationEntry = checkCamera(o, where);
  if (o.rms !== undefined) {
    if (typeof o.rms !== 'number' || !(o.rms >= 0) || o.rms > 100)
      fail(`${where}.rms`, `expected an RMS error in 0..100 px, got ${JSON.stringify(o.rms)}`);
    out.rms = o.rms;
  }
  if (o.views !== undefined) {
    if (typeof o.views === 'number') {
      if (!Number.isInteger(o.views) || o.views < 0 || o.views > 10000)
        fail(`${where}.views`, `expected a count of views in 0..10000 or a list of {image, errorPx}, got ${o.views}`);
      out.views = o.views;
    } else if (Array.isArray(o.views)) {
      out.views = o.views.map((v, i) => {
        const e = v as Record<string, unknown>;
        if (!e || typeof e !== 'object' || typeof e.image !== 'string' || typeof e.errorPx !== 'number' || !Number.isFinite(e.errorPx)) {
          fail(`${where}.views[${i}]`, 'expected {image: string, errorPx: number}');
        }
        return { image: e.image, errorPx: e.errorPx };
      });
    } else fail(`${where}.views`, `expected a count of views or a list of {image, errorPx}, got ${JSON.stringify(o.views)}`);
  }
  if (o.createdAt !== undefined) {
    if (typeof o.createdAt !== 'string' || Number.isNaN(Date.parse(o.createdAt)))
      fail(`${where}.createdAt`, `expected an ISO 8601 date, got ${JSON.stringify(o.createdAt)}`);
    out.createdAt = o.createdAt;
  }
  if (o.rejected !== undefined) {
    if (!Array.isArray(o.rejected)) fail(`${where}.rejected`, 'expected a list of {image, reason}');
    out.rejected = o.rejected.map((v, i) => {
      const e = v as Record<string, unknown>;
      if (!e || typeof e !== 'object' || typeof e.image !== 'string' || typeof e.reason !== 'string')
        fail(`${where}.rejected[${i}]`, 'expected {image: string, reason: string}');
      return { image: e.image, reason: e.reason };
    });
  }
  if (o.std !== undefined) {
    const s = o.std as Record<string, unknown>;
    if (!s || typeof s !== 'object' || Array.isArray(s))
      fail(`${where}.std`, 'expected an object of standard deviations {fx, fy, cx, cy, k1, k2, p1, p2, k3}');
    const std: Record<string, number> = {};
    for (const k of CAMERA_KEYS.slice(2)) {
      if (typeof s[k] !== 'number' || !Number.isFinite(s[k]) || (s[k] as number) < 0)
        fail(`${where}.std.${k}`, `expected a non-negative number, got ${JSON.stringify(s[k])}`);
      std[k] = s[k] as number;
    }
    out.std = std as CalibrationEntry['std'];
  }
  if (o.grid !== undefined) {
    const g = o.grid as Record<string, unknown>;
    if (
      !g ||
      typeof g !== 'object' ||
      !Number.isInteger(g.cols) ||
      !Number.isInteger(g.rows) ||
      typeof g.spacingM !== 'number' ||
      !(g.spacingM > 0)
    ) {
      fail(`${where}.grid`, `expected {cols, rows, spacingM}, got ${JSON.stringify(o.grid)}`);
    }
    out.grid = { cols: g.cols as number, rows: g.rows as number, spacingM: g.spacingM as number };
  }
  if (o.cameraName !== undefined) {
    if (typeof o.cameraName !== 'string' || o.cameraName.length > 128)
      fail(`${where}.cameraName`, 'expected a name of at most 128 characters');
    out.cameraName = o.cameraName;
  }
  return out;
}

/** Every entry of our JSON (an object or a list of them); errors name the entry and the field. */
export function readJsonCalibrations(text: string): CalibrationEntry[] {
  let x: unknown;
  try {
    x = JSON.parse(text);
  } catch (e) {
    throw new Error(`calibration: not valid JSON (${(e as Error).message})`);
  }
  if (Array.isArray(x)) {
    if (x.length === 0) throw new Error('calibration: the list is empty');
    return x.map((e, i) => parseEntry(e, `calibration[${i}]`));
  }
  return [parseEntry(x, 'calibration')];
}

/** Our JSON: the 11 numbers first in a fixed order, then rms, views, createdAt, rejected, std, grid when present; a list gives a list. */
export function writeJsonCalibrations(entries: CalibrationEntry | readonly CalibrationEntry[], indent = 2): string {
  const ordered = (x: CalibrationEntry) => {
    const o: Record<string, unknown> = {};
    for (const k of CAMERA_KEYS) o[k] = x[k];
    for (const k of ['rms', 'views', 'createdAt', 'rejected', 'std', 'grid', 'cameraName'] as const) if (x[k] !== undefined) o[k] = x[k];
    return o;
  };
  return (
    JSON.stringify(
      Array.isArray(entries) ? (entries as readonly CalibrationEntry[]).map(ordered) : ordered(entries as CalibrationEntry),
      null,
      indent,
    ) + '\n'
  );
}
