// Reads the calibration files `--calib` takes: a JSON object or a list of them, each with the camera's eleven numbers.
import { readFileSync } from 'node:fs';
import { idealCamera, type CameraModel } from '@roundel/geometry';

const keys = ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const;

/** Parses one calibration object; throws an Error naming the field that is missing or wrong. */
export function parseCameraModel(value: unknown, where: string): CameraModel {
  if (typeof value !== 'object' || value === null || Array.isArray(value)) throw new Error(`${where}: expected an object with ${keys.join(', ')}`);
  const o = value as Record<string, unknown>;
  const out: Record<string, number> = {};
  for (const k of keys) {
    const v = o[k];
    if (typeof v !== 'number' || !Number.isFinite(v)) throw new Error(`${where}: "${k}" must be a finite number (got ${JSON.stringify(v)})`);
    out[k] = v;
  }
  for (const k of ['width', 'height'] as const) {
    if (!Number.isInteger(out[k]) || out[k] <= 0) throw new Error(`${where}: "${k}" must be a positive integer (got ${out[k]})`);
  }
  for (const k of ['fx', 'fy'] as const) if (out[k] <= 0) throw new Error(`${where}: "${k}" must be > 0 (got ${out[k]})`);
  return out as unknown as CameraModel;
}

/** Loads a calibration file (object or list); throws an Error starting with the file name. */
export function loadCalibrationFile(path: string): CameraModel[] {
  let text: string;
  try {
    text = readFileSync(path, 'utf8');
  } catch (e) {
    throw new Error(`${path}: cannot read calibration (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
  }
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (e) {
    throw new Error(`${path}: calibration is not valid JSON (${(e as Error).message})`);
  }
  const list = Array.isArray(json) ? json : [json];
  if (list.length === 0) throw new Error(`${path}: calibration list is empty`);
  return list.map((v, i) => parseCameraModel(v, Array.isArray(json) ? `${path}[${i}]` : path));
}

/** A camera for images without a calibration: no distortion, principal point at the centre, ~53° horizontal field of view. */
export function defaultCamera(width: number, height: number): CameraModel {
  return idealCamera(width, height, width);
}
