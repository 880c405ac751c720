// ROS camera_info YAML, as camera_calibration (camera_calibration_parsers) writes it: image_width, image_height,
// camera_name, camera_matrix, distortion_model, distortion_coefficients, rectification_matrix, projection_matrix.
import type { CameraModel } from '../types.ts';
import { checkCamera, dOf, fail, fiveCoefficients, fromK, kOf, num, type CalibrationEntry } from './entry.ts';
import { yamlMapping } from './opencv-format.ts';

/** distortion_model values with the OpenCV radial-tangential model we use (rational_polynomial only with k4..k6 = 0). */
const MODELS = ['plumb_bob', 'rational_polynomial'];

function rosMatrix(o: Record<string, unknown>, key: string, rows: number, cols: number | null): number[] {
  const node = o[key];
  if (node === undefined) fail(`ROS camera_info.${key}`, 'missing');
  const m = node as Record<string, unknown>;
  if (!m || typeof m !== 'object' || !Array.isArray(m.data))
    fail(`ROS camera_info.${key}`, `expected {rows, cols, data: [...]}, got ${JSON.stringify(node)}`);
  const data = (m.data as unknown[]).map((v, i) => {
    if (typeof v !== 'number' || !Number.isFinite(v))
      fail(`ROS camera_info.${key}.data[${i}]`, `expected a finite number, got ${JSON.stringify(v)}`);
    return v;
  });
  if (m.rows !== undefined && m.cols !== undefined && Number(m.rows) * Number(m.cols) !== data.length) {
    fail(`ROS camera_info.${key}`, `rows × cols = ${String(m.rows)} × ${String(m.cols)} but data holds ${data.length} numbers`);
  }
  if (cols !== null && data.length !== rows * cols)
    fail(`ROS camera_info.${key}`, `expected ${rows}x${cols} = ${rows * cols} numbers, got ${data.length}`);
  return data;
}

export function readRosYaml(text: string): CalibrationEntry[] {
  const o = yamlMapping(text, 'ROS camera_info');
  const where = 'ROS camera_info';
  for (const k of ['image_width', 'image_height']) if (o[k] === undefined) fail(`${where}.${k}`, 'missing');
  const model = o.distortion_model ?? 'plumb_bob';
  if (typeof model !== 'string' || !MODELS.includes(model)) {
    fail(
      `${where}.distortion_model`,
      `"${String(model)}" is not supported; expected plumb_bob (or rational_polynomial with k4 = k5 = k6 = 0) — equidistant (fisheye) lenses need another model`,
    );
  }
  const k = fromK(rosMatrix(o, 'camera_matrix', 3, 3), `${where}.camera_matrix`);
  const d = fiveCoefficients(rosMatrix(o, 'distortion_coefficients', 1, null), `${where}.distortion_coefficients`);
  const out: CalibrationEntry = checkCamera({ width: o.image_width, height: o.image_height, ...k, ...d }, where);
  if (o.rectification_matrix !== undefined) {
    const r = rosMatrix(o, 'rectification_matrix', 3, 3);
    const identity = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    if (r.some((v, i) => Math.abs(v - identity[i]) > 1e-9))
      fail(
        `${where}.rectification_matrix`,
        'is not the identity: a stereo-rectified camera is not supported (its poses would be in the rectified frame)',
      );
  }
  if (typeof o.camera_name === 'string' && o.camera_name) out.cameraName = o.camera_name;
  return [out];
}

function block(name: string, rows: number, cols: number, data: number[]): string {
  return `${name}:\n  rows: ${rows}\n  cols: ${cols}\n  data: [${data.map(num).join(', ')}]\n`;
}

/** camera_info YAML as camera_calibration writes it (plumb_bob; R = identity, P = [K | 0]). */
export function writeRosYaml(entries: readonly CalibrationEntry[]): string {
  if (entries.length !== 1) throw new Error(`ROS camera_info holds one camera; export one resolution (got ${entries.length})`);
  const e = entries[0] as CalibrationEntry & CameraModel;
  const name = (e.cameraName ?? 'roundel_camera').replace(/[^A-Za-z0-9_]/g, '_');
  return (
    `image_width: ${e.width}\nimage_height: ${e.height}\ncamera_name: ${name}\n` +
    block('camera_matrix', 3, 3, kOf(e)) +
    `distortion_model: plumb_bob\n` +
    block('distortion_coefficients', 1, 5, dOf(e)) +
    block('rectification_matrix', 3, 3, [1, 0, 0, 0, 1, 0, 0, 0, 1]) +
    block('projection_matrix', 3, 4, [e.fx, 0, e.cx, 0, 0, e.fy, e.cy, 0, 0, 0, 1, 0])
  );
}
