// GET /api/calibrations/<deviceId>[?format=json|opencv-yaml|opencv-xml|ros-yaml][&resolution=WxH]: a camera's stored
// calibrations as a file, written by @roundel/calibration (the dashboard's Export links).
import {
  CALIBRATION_FILE_TYPES,
  CALIBRATION_FORMATS,
  pickCalibration,
  writeCalibrationFile,
  type CalibrationFormat,
} from '@roundel/calibration';
import { DeviceId, type Calibration } from '@roundel/protocol';

export interface CalibrationFileResponse {
  status: number;
  type: string;
  body: string;
  filename?: string;
}

const text = (status: number, body: string): CalibrationFileResponse => ({ status, type: 'text/plain; charset=utf-8', body: body + '\n' });

/** The response for one device's calibrations (`stored`: by "WxH"), or an error naming what is wrong. */
export function calibrationFileResponse(
  rawId: string,
  query: URLSearchParams,
  stored: Record<string, Record<string, Calibration>>,
): CalibrationFileResponse {
  let deviceId: string;
  try {
    deviceId = decodeURIComponent(rawId);
  } catch {
    return text(400, 'the device id does not decode');
  }
  if (!DeviceId.safeParse(deviceId).success) return text(400, `"${deviceId.slice(0, 64)}" is not a device id`);
  const format = (query.get('format') ?? 'json') as CalibrationFormat;
  if (!CALIBRATION_FORMATS.includes(format))
    return text(400, `format must be one of ${CALIBRATION_FORMATS.join(', ')}, got ${JSON.stringify(format)}`);
  const per = Object.hasOwn(stored, deviceId) ? stored[deviceId] : undefined;
  const all = per ? Object.values(per).sort((a, b) => a.width - b.width || a.height - b.height) : [];
  if (all.length === 0) return text(404, `camera ${deviceId} has no calibration on this hub`);
  const res = query.get('resolution');
  let entries = all;
  if (res !== null) {
    const m = /^(\d{1,5})x(\d{1,5})$/.exec(res);
    if (!m) return text(400, `resolution must be WIDTHxHEIGHT like 1280x720, got ${JSON.stringify(res)}`);
    try {
      entries = [pickCalibration(all, { width: Number(m[1]), height: Number(m[2]) })];
    } catch (e) {
      return text(404, `camera ${deviceId}: ${(e as Error).message}`);
    }
  } else if (format !== 'json' && all.length > 1) {
    entries = [all.reduce((a, b) => (b.createdAt > a.createdAt ? b : a))];
  }
  const t = CALIBRATION_FILE_TYPES[format];
  const name = `${deviceId.replace(/[^A-Za-z0-9_-]/g, '_').slice(0, 64)}-${entries.length === 1 ? `${entries[0].width}x${entries[0].height}` : 'all'}${t.suffix}`;
  return { status: 200, type: `${t.mime}; charset=utf-8`, body: writeCalibrationFile(entries, format), filename: name };
}
