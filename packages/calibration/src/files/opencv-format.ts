// OpenCV FileStorage (cv::FileStorage) YAML and XML: camera_matrix and distortion_coefficients as opencv-matrix,
// image_width / image_height, and the quality fields OpenCV's calibration sample writes.
import { XMLParser } from 'fast-xml-parser';
import { parseDocument } from 'yaml';
import type { CameraModel } from '../types.ts';
import { checkCamera, dOf, fail, fiveCoefficients, fromK, kOf, num, type CalibrationEntry } from './entry.ts';

const K_NAMES = ['camera_matrix', 'cameraMatrix', 'K', 'intrinsic_matrix', 'intrinsics'];
const D_NAMES = ['distortion_coefficients', 'dist_coeffs', 'distCoeffs', 'distortion_coeffs', 'D'];

/** The numbers of an opencv-matrix node ({rows, cols, dt, data}) or a plain list, checked against rows × cols. */
function matrix(node: unknown, where: string): number[] {
  if (Array.isArray(node)) return node.map((v, i) => finiteAt(v, `${where}[${i}]`));
  if (!node || typeof node !== 'object') fail(where, `expected an opencv-matrix {rows, cols, dt, data}, got ${JSON.stringify(node)}`);
  const m = node as Record<string, unknown>;
  let data: unknown[];
  if (Array.isArray(m.data)) data = m.data;
  else if (typeof m.data === 'string') data = m.data.trim().split(/\s+/).filter(Boolean);
  else fail(`${where}.data`, 'expected the matrix numbers');
  const out = data.map((v, i) => finiteAt(v, `${where}.data[${i}]`));
  const rows = Number(m.rows),
    cols = Number(m.cols);
  if (m.rows !== undefined && m.cols !== undefined && rows * cols !== out.length)
    fail(where, `rows × cols = ${rows} × ${cols} but data holds ${out.length} numbers`);
  return out;
}

function finiteAt(v: unknown, where: string): number {
  const n = typeof v === 'number' ? v : typeof v === 'string' && v.trim() !== '' ? Number(v) : NaN;
  if (!Number.isFinite(n)) fail(where, `expected a finite number, got ${JSON.stringify(v)}`);
  return n;
}

function pick(o: Record<string, unknown>, names: string[]): unknown {
  for (const n of names) if (o[n] !== undefined) return o[n];
  return undefined;
}

/** A FileStorage mapping (from YAML or XML) → one entry. */
function fromStorage(o: Record<string, unknown>, where: string): CalibrationEntry {
  const kNode = pick(o, K_NAMES);
  if (kNode === undefined)
    fail(where, `no camera matrix: expected one of ${K_NAMES.join(', ')} (keys present: ${Object.keys(o).join(', ') || 'none'})`);
  const dNode = pick(o, D_NAMES);
  if (dNode === undefined) fail(where, `no distortion coefficients: expected one of ${D_NAMES.join(', ')}`);
  let width: unknown = o.image_width ?? o.imageWidth ?? o.width;
  let height: unknown = o.image_height ?? o.imageHeight ?? o.height;
  const size = o.image_size ?? o.imageSize;
  if ((width === undefined || height === undefined) && size !== undefined) [width, height] = matrix(size, `${where}.image_size`);
  if (width === undefined || height === undefined)
    fail(
      where,
      'no image size: expected image_width and image_height (or image_size [w, h]); a camera matrix means nothing without the resolution it was made at',
    );
  const k = fromK(matrix(kNode, `${where}.camera_matrix`), `${where}.camera_matrix`);
  const d = fiveCoefficients(matrix(dNode, `${where}.distortion_coefficients`), `${where}.distortion_coefficients`);
  const out: CalibrationEntry = checkCamera(
    { width: finiteAt(width, `${where}.image_width`), height: finiteAt(height, `${where}.image_height`), ...k, ...d },
    where,
  );
  const rms = o.avg_reprojection_error ?? o.rms;
  if (rms !== undefined) {
    const r = finiteAt(rms, `${where}.avg_reprojection_error`);
    if (r < 0 || r > 100) fail(`${where}.avg_reprojection_error`, `expected an RMS error in 0..100 px, got ${r}`);
    out.rms = r;
  }
  const frames = o.nr_of_frames ?? o.nframes;
  if (frames !== undefined) {
    const f = finiteAt(frames, `${where}.nr_of_frames`);
    if (!Number.isInteger(f) || f < 0) fail(`${where}.nr_of_frames`, `expected a count of views, got ${f}`);
    out.views = f;
  }
  const raw = o.calibration_time ?? o.calibrationDate;
  const time = typeof raw === 'string' ? raw.replace(/^"(.*)"$/, '$1') : undefined;
  if (time !== undefined && !Number.isNaN(Date.parse(time))) out.createdAt = new Date(Date.parse(time)).toISOString();
  return out;
}

/** Strips OpenCV's non-standard `%YAML:1.0` directive (YAML wants `%YAML 1.0`) and parses the one document. */
function yamlMapping(text: string, what: string): Record<string, unknown> {
  const doc = parseDocument(text.replace(/^\uFEFF?%YAML:\d\.\d[^\n]*\n/, ''), { uniqueKeys: false });
  if (doc.errors.length) throw new Error(`${what}: not valid YAML (${doc.errors[0].message.split('\n')[0]})`);
  const x = doc.toJS({ maxAliasCount: 100 }) as unknown;
  if (!x || typeof x !== 'object' || Array.isArray(x))
    throw new Error(`${what}: expected a YAML mapping of named values, got ${Array.isArray(x) ? 'a list' : JSON.stringify(x)}`);
  return x as Record<string, unknown>;
}

export function readOpenCvYaml(text: string): CalibrationEntry[] {
  return [fromStorage(yamlMapping(text, 'OpenCV YAML'), 'OpenCV YAML')];
}

export function readOpenCvXml(text: string): CalibrationEntry[] {
  let x: Record<string, unknown>;
  try {
    x = new XMLParser({ ignoreAttributes: true, parseTagValue: false, trimValues: true }).parse(text, true) as Record<string, unknown>;
  } catch (e) {
    throw new Error(`OpenCV XML: not valid XML (${(e as Error).message.split('\n')[0]})`);
  }
  const root = x.opencv_storage;
  if (!root || typeof root !== 'object')
    throw new Error(
      `OpenCV XML: expected an <opencv_storage> root element, got ${
        Object.keys(x)
          .filter((k) => !k.startsWith('?'))
          .map((k) => `<${k}>`)
          .join(', ') || 'none'
      }`,
    );
  return [fromStorage(root as Record<string, unknown>, 'OpenCV XML')];
}

function yamlMatrix(name: string, rows: number, cols: number, data: number[]): string {
  return `${name}: !!opencv-matrix\n   rows: ${rows}\n   cols: ${cols}\n   dt: d\n   data: [ ${data.map(num).join(', ')} ]\n`;
}

function one(entries: readonly CalibrationEntry[], what: string): CalibrationEntry {
  if (entries.length !== 1) throw new Error(`${what} holds one camera; export one resolution (got ${entries.length})`);
  return entries[0];
}

const viewCount = (e: CalibrationEntry) => (typeof e.views === 'number' ? e.views : e.views?.length);

/** FileStorage YAML as OpenCV's calibration sample writes it (readable by cv::FileStorage and by readOpenCvYaml). */
export function writeOpenCvYaml(entries: readonly CalibrationEntry[]): string {
  const e = one(entries, 'OpenCV YAML');
  let s = '%YAML:1.0\n---\n';
  if (e.createdAt) s += `calibration_time: "${e.createdAt}"\n`;
  const n = viewCount(e);
  if (n !== undefined) s += `nr_of_frames: ${n}\n`;
  s += `image_width: ${e.width}\nimage_height: ${e.height}\n`;
  s += yamlMatrix('camera_matrix', 3, 3, kOf(e as CameraModel));
  s += yamlMatrix('distortion_coefficients', 5, 1, dOf(e as CameraModel));
  if (e.rms !== undefined) s += `avg_reprojection_error: ${num(e.rms)}\n`;
  return s;
}

function xmlMatrix(name: string, rows: number, cols: number, data: number[]): string {
  return `<${name} type_id="opencv-matrix">\n  <rows>${rows}</rows>\n  <cols>${cols}</cols>\n  <dt>d</dt>\n  <data>\n    ${data.map(num).join(' ')}</data></${name}>\n`;
}

/** FileStorage XML (readable by cv::FileStorage and by readOpenCvXml). */
export function writeOpenCvXml(entries: readonly CalibrationEntry[]): string {
  const e = one(entries, 'OpenCV XML');
  let s = '<?xml version="1.0"?>\n<opencv_storage>\n';
  if (e.createdAt) s += `<calibration_time>"${e.createdAt}"</calibration_time>\n`;
  const n = viewCount(e);
  if (n !== undefined) s += `<nr_of_frames>${n}</nr_of_frames>\n`;
  s += `<image_width>${e.width}</image_width>\n<image_height>${e.height}</image_height>\n`;
  s += xmlMatrix('camera_matrix', 3, 3, kOf(e as CameraModel));
  s += xmlMatrix('distortion_coefficients', 5, 1, dOf(e as CameraModel));
  if (e.rms !== undefined) s += `<avg_reprojection_error>${num(e.rms)}</avg_reprojection_error>\n`;
  return s + '</opencv_storage>\n';
}

export { yamlMapping };
