// The camera page's Import/Export of calibration files, in every format @roundel/calibration reads and writes.
import {
  CALIBRATION_FILE_TYPES,
  CALIBRATION_FORMATS,
  calibrationMessageFields,
  pickCalibration,
  readCalibrationFile,
  writeCalibrationFile,
  type CalibrationFormat,
} from '@roundel/calibration';
import { Calibration, type Calibration as CalibrationT } from '@roundel/protocol';

export type ImportResult =
  { ok: true; calibration: CalibrationT; format: CalibrationFormat; rmsKnown: boolean } | { ok: false; message: string };

/** Reads a file's text, picks the entry for the stream's resolution (any single entry when no camera runs) and checks it as the hub will. */
export function importCalibrationText(text: string, resolution: { width: number; height: number } | null, nowIso: string): ImportResult {
  try {
    const file = readCalibrationFile(text);
    const entry = pickCalibration(file.entries, resolution ?? undefined);
    const r = Calibration.safeParse(calibrationMessageFields(entry, nowIso));
    if (!r.success) return { ok: false, message: r.error.issues.map((i) => `${i.path.join('.')}: ${i.message}`).join('; ') };
    return { ok: true, calibration: r.data, format: file.format, rmsKnown: entry.rms !== undefined };
  } catch (err) {
    return { ok: false, message: err instanceof Error ? err.message : String(err) };
  }
}

/** The file to download for a calibration in a format. */
export function exportCalibrationFile(c: CalibrationT, format: CalibrationFormat): { name: string; mime: string; text: string } {
  if (!CALIBRATION_FORMATS.includes(format)) throw new Error(`unknown calibration format ${String(format)}`);
  const t = CALIBRATION_FILE_TYPES[format];
  return { name: `roundel-calibration-${c.width}x${c.height}${t.suffix}`, mime: t.mime, text: writeCalibrationFile([c], format) };
}

export { CALIBRATION_FILE_TYPES, CALIBRATION_FORMATS };
