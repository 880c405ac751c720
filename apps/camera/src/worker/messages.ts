// Every message between the page and the detector worker. The worker is the only code that drives the detector.
import type { CameraModel } from '@roundel/geometry';
import type { DetectedTarget } from '@roundel/protocol';

/** What the worker needs to turn an ellipse into a pose; sent at start and whenever the hub's settings change. */
export interface LocateSettings {
  /** Outer / inner diameter of the printed ring, metres (defaults 0.122 / 0.050). */
  outerDiameterM: number;
  innerDiameterM: number;
  /** Edge noise, 1 sigma px, that scales the predicted stdM (default 0.1). */
  pixelNoisePx: number;
}

/** Detector options the hub may change at run time (a subset of @roundel/detector's DetectorOptions). */
export interface DetectorPatch {
  innerDiameterM?: number;
  outerDiameterM?: number;
  maxTargets?: number;
  track?: boolean;
  fullScanEvery?: number;
  minOuterPixels?: number;
}

export type PageToWorker =
  /** First message: where the wasm is, the detector options and the pose settings. */
  | { type: 'init'; wasmUrl: string; detector: DetectorPatch; locate: LocateSettings }
  /** Fast path: MediaStreamTrackProcessor's readable (transferred); replaces any previous source. */
  | { type: 'stream'; readable: ReadableStream<VideoFrame> }
  /** Fallback path: one frame as an ImageBitmap (transferred); captureTimeMs on the epoch clock. */
  | { type: 'bitmap'; bitmap: ImageBitmap; captureTimeMs: number }
  /** Hub pause / resume: paused = frames are read and closed but not processed. */
  | { type: 'setPaused'; paused: boolean }
  /** The camera's current frame rate (getSettings), for counting frames the source dropped. */
  | { type: 'frameRate'; fps: number }
  | { type: 'settings'; detector: DetectorPatch; locate: LocateSettings }
  /** Calibrated intrinsics, or null for the default model built from the frame size. */
  | { type: 'camera'; camera: CameraModel | null }
  /** Stops reading the current stream (camera restart). */
  | { type: 'stopStream' };

/** Per-frame wall time in the worker, ms. */
export interface FrameTimings {
  /** VideoFrame → luma (or RGBA) bytes: copyTo, or drawImage + getImageData on the fallback. */
  grabMs: number;
  /** detector.detect / detectRGBA, including the copy into wasm memory. */
  detectMs: number;
  /** ellipseToPose + edge distances for every target. */
  locateMs: number;
  /** grab + detect + locate. */
  totalMs: number;
}

export interface FrameResult {
  /** Processed-frame counter in this worker (0, 1, 2, ...). */
  frameId: number;
  /** Capture time on the epoch clock (ms since 1970), from the VideoFrame timestamp when it is on that clock. */
  captureTimeMs: number;
  width: number;
  height: number;
  /** VideoFrame.format (e.g. I420, NV12) or 'bitmap' on the fallback. */
  pixelFormat: string;
  /** Which detector entry point ran: raw luma plane, or RGBA converted in wasm. */
  path: 'luma' | 'rgba';
  /** true when the default camera model (no calibration for this size) was used. */
  uncalibrated: boolean;
  targets: DetectedTarget[];
  timings: FrameTimings;
  /** Detector's own stage timings, ms (copy, track, prescan, scan, total). */
  detectorMs: { copy: number; track: number; prescan: number; scan: number; total: number };
  fullScan: boolean;
}

/** Counters since the worker started. */
export interface WorkerCounters {
  /** Frames taken from the source (stream reads or bitmaps). */
  framesRead: number;
  /** Frames run through the detector. */
  processed: number;
  /** Frames closed unprocessed because a newer one was already waiting. */
  skippedStale: number;
  /** Frames closed unprocessed while paused. */
  skippedPaused: number;
  /** Frames the source dropped before the worker could read them, estimated from gaps in VideoFrame timestamps. */
  sourceDropped: number;
  paused: boolean;
}

export type WorkerToPage =
  | { type: 'ready' }
  | { type: 'frame'; result: FrameResult; counters: WorkerCounters }
  /** Sent twice a second so the page sees reads and skips while paused. */
  | { type: 'counters'; counters: WorkerCounters }
  /** Fallback path: the worker is free for the next bitmap. */
  | { type: 'bitmapDone' }
  | { type: 'error'; message: string; fatal: boolean };
