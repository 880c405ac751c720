// Reads the calibration files `--calib` takes, through @roundel/calibration's one reader: our JSON (object or list,
// or the 11-key form), OpenCV FileStorage YAML/XML, ROS camera_info YAML.
import { readFileSync } from 'node:fs';
import { readCalibrationFile } from '@roundel/calibration';
import { cameraModelOf, type CameraModel } from '@roundel/geometry';

/** Loads a calibration file of any format (every entry); throws an Error starting with the file name. */
export function loadCalibrationFile(path: string): CameraModel[] {
  let text: string;
  try {
    text = readFileSync(path, 'utf8');
  } catch (e) {
    throw new Error(`${path}: cannot read calibration (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
  }
  try {
    return readCalibrationFile(text).entries.map(cameraModelOf);
  } catch (e) {
    throw new Error(`${path}: ${(e as Error).message}`);
  }
}
