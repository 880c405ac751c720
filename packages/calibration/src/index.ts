export type { CameraModel, Vec2, Vec3, Blob, BlobFinder } from './types.ts';
export {
  findCircleGrid,
  asymmetricGridObjectPoints,
  resolveGridOptions,
  defaultGridOptions,
  type GridOptions,
  type GridResult,
  type GridFound,
  type GridRejected,
  type GridRejectCode,
  type GridQuality,
} from './grid.ts';
export {
  calibrateCamera,
  defaultCalibrateOptions,
  type CalibrateOptions,
  type CalibrationView,
  type CalibrationResult,
  type CalibratedView,
  type StdDeviations,
} from './calibrate.ts';
export { projectWithPose, distortToPixel, rodrigues } from './camera-math.ts';
export { circleCentreBias } from './circle-bias.ts';
export {
  calibrationCoverage,
  viewTilt,
  type Coverage,
  type CoverageCell,
  type CoverageOptions,
  type TiltDirection,
  type ViewTilt,
} from './coverage.ts';
export { calibrationToJSON, parseCalibrationJSON, parseCalibrationList, calibrationFileFromResult, type CalibrationFile } from './json.ts';
export { loadOpenCV } from './opencv.ts';
export {
  CALIBRATION_FORMATS,
  CALIBRATION_FILE_TYPES,
  detectCalibrationFormat,
  readCalibrationFile,
  pickCalibration,
  writeCalibrationFile,
  calibrationMessageFields,
  CAMERA_KEYS,
  type CalibrationEntry,
  type CalibrationFormat,
  type CalibrationFileContents,
} from './files/index.ts';
