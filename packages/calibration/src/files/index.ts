// Calibration files: no opencv.js, no detector, no DOM, no Node — the camera page, the dashboard, the hub and the CLI tools use it.
export { CALIBRATION_FORMATS, type CalibrationEntry, type CalibrationFormat } from './entry.ts';
export {
  detectCalibrationFormat,
  readCalibrationFile,
  pickCalibration,
  writeCalibrationFile,
  calibrationMessageFields,
  CALIBRATION_FILE_TYPES,
  type CalibrationFileContents,
} from './read.ts';
export { writeJsonCalibrations } from './json-format.ts';
export { CAMERA_KEYS } from './entry.ts';
