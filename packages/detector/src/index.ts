// @roundel/detector's public API: the Detector (src/detector.ts) over the wasm core (assembly/), its types, options
// and the marker-ID helpers.

export { defaultOptions, type DetectorOptions, type DetectorOptionsPatch } from './options.ts';
export {
  rejectionReasons,
  type Blob,
  type DetectionDebug,
  type DetectionResult,
  type DetectionStats,
  type Detector,
  type Ellipse,
  type Explanation,
  type FindBlobsOptions,
  type Target,
} from './types.ts';
export { createDetector, i420Bytes, maxFramePixels } from './detector.ts';
// Marker IDs (README-ids.md): code sets, decoding, and the pose/yaw helpers that use a decoded code.
export * from './idcode.ts';
export * from './decode.ts';
export * from './ids.ts';

/** URL of the compiled detector (build with `npm run build:wasm`); Node reads it with readFileSync, the browser fetches it. */
export const detectorWasmUrl = new URL('../build/detector.wasm', import.meta.url);
