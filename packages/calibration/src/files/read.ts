// The one reader and writer of calibration files: detects the format, reads every entry, picks the one for a
// resolution with a sentence naming what does not match, and writes each format.
import { CALIBRATION_FORMATS, type CalibrationEntry, type CalibrationFormat } from './entry.ts';
import { readJsonCalibrations, writeJsonCalibrations } from './json-format.ts';
import { readOpenCvXml, readOpenCvYaml, writeOpenCvXml, writeOpenCvYaml } from './opencv-format.ts';
import { readRosYaml, writeRosYaml } from './ros-format.ts';

export interface CalibrationFileContents {
  format: CalibrationFormat;
  entries: CalibrationEntry[];
}

const ROS_KEYS = /^(distortion_model|projection_matrix|rectification_matrix|camera_name)\s*:/m;

/** Which format a file's text is in: JSON by its first character, XML by `<`, YAML split into OpenCV (its tags) and ROS (its keys). */
export function detectCalibrationFormat(text: string): CalibrationFormat {
  const t = text.replace(/^\uFEFF/, '').trimStart();
  if (t.startsWith('{') || t.startsWith('[')) return 'json';
  if (t.startsWith('<')) return 'opencv-xml';
  if (/^%YAML:/.test(t) || /!!opencv-matrix/.test(t)) return 'opencv-yaml';
  if (ROS_KEYS.test(t)) return 'ros-yaml';
  if (/^[A-Za-z_][\w]*\s*:/m.test(t)) return 'opencv-yaml';
  throw new Error('calibration: not a calibration file: expected our JSON, OpenCV FileStorage YAML or XML, or ROS camera_info YAML');
}

/** Reads a calibration file of any known format (`format` forces one). Throws an Error naming the format and the field. */
export function readCalibrationFile(text: string, format?: CalibrationFormat): CalibrationFileContents {
  if (typeof text !== 'string') throw new Error('calibration: expected the file as text');
  if (format !== undefined && !CALIBRATION_FORMATS.includes(format))
    throw new Error(`calibration: unknown format "${String(format)}"; expected one of ${CALIBRATION_FORMATS.join(', ')}`);
  if (text.trim() === '') throw new Error('calibration: the file is empty');
  const f = format ?? detectCalibrationFormat(text);
  const body = text.replace(/^\uFEFF/, '');
  const entries =
    f === 'json'
      ? readJsonCalibrations(body)
      : f === 'opencv-yaml'
        ? readOpenCvYaml(body)
        : f === 'opencv-xml'
          ? readOpenCvXml(body)
          : readRosYaml(body);
  return { format: f, entries };
}

const size = (e: { width: number; height: number }) => `${e.width}x${e.height}`;

/**
 * The entry for a stream of `resolution`; without one, the only entry. When nothing matches, the error lists the
 * sizes the file has and says whether one has the same aspect ratio (recalibrate, or stream at that size).
 */
export function pickCalibration<T extends { width: number; height: number }>(
  entries: readonly T[],
  resolution?: { width: number; height: number },
): T {
  if (entries.length === 0) throw new Error('calibration: the file holds no calibration');
  if (!resolution) {
    if (entries.length > 1)
      throw new Error(
        `calibration: the file holds ${entries.length} calibrations (${entries.map(size).join(', ')}); pass the resolution to pick one`,
      );
    return entries[0];
  }
  const m = entries.find((e) => e.width === resolution.width && e.height === resolution.height);
  if (m) return m;
  const aspect = (e: { width: number; height: number }) => e.width / e.height;
  const same = entries.filter((e) => Math.abs(aspect(e) - aspect(resolution)) < 1e-3);
  const have = entries.length === 1 ? `it is for ${size(entries[0])}` : `it has ${entries.map(size).join(', ')}`;
  const hint = same.length
    ? `; ${same.map(size).join(', ')} has the same aspect ratio: stream at that size or calibrate at ${size(resolution)}`
    : '; calibrate at this resolution or stream at one the file has';
  throw new Error(`calibration: no entry for the stream's ${size(resolution)} (${have})${hint}`);
}

/** Writes entries in a format; OpenCV and ROS files hold one camera (pick one resolution first). */
export function writeCalibrationFile(entries: readonly CalibrationEntry[], format: CalibrationFormat): string {
  if (entries.length === 0) throw new Error('calibration: nothing to write');
  switch (format) {
    case 'json':
      return writeJsonCalibrations(entries.length === 1 ? entries[0] : entries);
    case 'opencv-yaml':
      return writeOpenCvYaml(entries);
    case 'opencv-xml':
      return writeOpenCvXml(entries);
    case 'ros-yaml':
      return writeRosYaml(entries);
    default:
      throw new Error(`calibration: unknown format "${String(format)}"; expected one of ${CALIBRATION_FORMATS.join(', ')}`);
  }
}

/** File name ending and MIME type of each format. */
export const CALIBRATION_FILE_TYPES: Record<CalibrationFormat, { suffix: string; mime: string; label: string }> = {
  json: { suffix: '.json', mime: 'application/json', label: 'Roundel JSON' },
  'opencv-yaml': { suffix: '.opencv.yaml', mime: 'application/x-yaml', label: 'OpenCV YAML' },
  'opencv-xml': { suffix: '.opencv.xml', mime: 'application/xml', label: 'OpenCV XML' },
  'ros-yaml': { suffix: '.ros.yaml', mime: 'application/x-yaml', label: 'ROS camera_info YAML' },
};

/**
 * What a camera uploads (the hub's `calibration` message fields): the 11 numbers, rms (0 when the file does not
 * say), the view count (1 when the file does not say) and createdAt (`nowIso` when absent).
 */
export function calibrationMessageFields(
  e: CalibrationEntry,
  nowIso: string,
): {
  width: number;
  height: number;
  fx: number;
  fy: number;
  cx: number;
  cy: number;
  k1: number;
  k2: number;
  p1: number;
  p2: number;
  k3: number;
  rms: number;
  views: number;
  createdAt: string;
} {
  const views = typeof e.views === 'number' ? e.views : e.views?.length;
  return {
    width: e.width,
    height: e.height,
    fx: e.fx,
    fy: e.fy,
    cx: e.cx,
    cy: e.cy,
    k1: e.k1,
    k2: e.k2,
    p1: e.p1,
    p2: e.p2,
    k3: e.k3,
    rms: e.rms ?? 0,
    views: views && views > 0 ? views : 1,
    createdAt: e.createdAt ?? nowIso,
  };
}
