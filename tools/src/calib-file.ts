// Reads the calibration files `--calib` takes, through @roundel/calibration's one reader: our JSON (object or list,
// or the 11-key form), OpenCV FileStorage YAML/XML, ROS camera_info YAML.
import { readFileSync } from 'node:fs';
import { readCalibrationFile } from '@roundel/calibration';
import type { CameraModel } from '@roundel/geometry';

/** Loads a calibration file of any format (every entry); throws an Error starting with the file name. */
export function loadCalibrationFile(path: string): CameraModel[] {
  let text: string;
  try {
    text = readFileSync(path, 'utf8');
  } catch (e) {
    throw new Error(`${path}: cannot read calibration (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
  }
  try {
    return readCalibrationFile(text).entries.map((e) => ({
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
    }));
  } catch (e) {
    throw new Error(`${path}: ${(e as Error).message}`);
  }
}
