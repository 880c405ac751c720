// Every message between the page and the detector worker. The worker is the only code that drives the detector.
import type { CameraModel } from '@roundel/geometry';
import type { DetectedTarget } from '@roundel/protocol';
import type { ClockSource, Presented } from './capture-clock.ts';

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
  /** The printed ID set (hub settings idBits / idMinHamming). */
  ids?: { bits: number; minHamming: number };
}

export type PageToWorker =
  /** First message: where the wasm is, the detector options and the pose settings. */
  | { type: 'init'; wasmUrl: string; detector: DetectorPatch; locate: LocateSettings }
  /** Fast path: MediaStreamTrackProcessor's readable (transferred); replaces any previous source. */
  | { type: 'stream'; readable: ReadableStream<VideoFrame> }
  /** Fallback path: one frame as an ImageBitmap (transferred); captureTimeMs on the epoch clock. */
  | { type: 'bitmap'; bitmap: ImageBitmap; captureTimeMs: number }
  /** Frames the preview presented (requestVideoFrameCallback: mediaTime s, captureTime on the epoch clock), for the capture clock. */
  | { type: 'presented'; frames: Presented[] }
  /** Hub pause / resume: paused = frames are read and closed but not processed. */
  | { type: 'setPaused'; paused: boolean }
  /** The camera's current frame rate (getSettings), for counting frames the source dropped. */
  | { type: 'frameRate'; fps: number }
  | { type: 'settings'; detector: DetectorPatch; locate: LocateSettings }
  /** Calibrated intrinsics, or null for the default model built from the frame size. */
  | { type: 'camera'; camera: CameraModel | null }
  /** Stops reading the current stream (camera restart). */
  | { type: 'stopStream' }
  /** Device report on recorded frames: times detect + locate on `frames` synthetic frames (5 rings) at each size. */
  | { type: 'benchFrames'; sizes: [number, number][]; frames: number };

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
  /** Which detector entry point ran: the luma plane written by copyTo straight into the detector's memory, a luma plane
   * copied in, or RGBA converted in wasm. */
  path: 'in-place' | 'luma' | 'rgba';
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
  /** How the last frame's capture time was found (capture-clock.ts). */
  clock: ClockSource;
  /** Once the preview's frames pair with the stream's: how much later the quickest delivery alone would stamp frames, ms. */
  clockLeadMs: number | null;
}

/** The counters of a worker that has read nothing yet. */
export function emptyCounters(): WorkerCounters {
  return {
    framesRead: 0,
    processed: 0,
    skippedStale: 0,
    skippedPaused: 0,
    sourceDropped: 0,
    paused: false,
    clock: 'arrival',
    clockLeadMs: null,
  };
}

export type WorkerToPage =
  | { type: 'ready' }
  | { type: 'frame'; result: FrameResult; counters: WorkerCounters }
  /** Sent twice a second so the page sees reads and skips while paused. */
  | { type: 'counters'; counters: WorkerCounters }
  /** Fallback path: the worker is free for the next bitmap. */
  | { type: 'bitmapDone' }
  | { type: 'error'; message: string; fatal: boolean }
  /** Answer to benchFrames: median ms per frame (detect + locate) and the fps that allows. */
  | { type: 'benchResult'; results: { width: number; height: number; fps: number; msPerFrame: number; targets: number }[] };

// ---------------------------------------------------------------- calibration worker (worker/calibration-worker.ts)

/** One accepted view of the calibration sheet, as kept by the calibration worker. */
export interface CalViewSummary {
  /** Grid centre, px; grid size (sqrt of the outer quadrilateral's area), px; sheet tilt, degrees. */
  centrePx: [number, number];
  sizePx: number;
  tiltDeg: number;
  blurPx: number;
}

export interface CalCoverageCell {
  x0: number;
  y0: number;
  x1: number;
  y1: number;
  views: number;
  covered: boolean;
}

export interface CalCoverage {
  cells: CalCoverageCell[];
  tilts: Record<'frontal' | 'left' | 'right' | 'up' | 'down', number>;
  missing: string[];
  complete: boolean;
}

export interface CalResult {
  camera: CameraModel;
  rms: number;
  /** Views the solve used, and those it dropped as outliers (with the reason). */
  viewsUsed: number;
  dropped: { index: number; reason: string }[];
  std: { fx: number; fy: number; cx: number; cy: number };
  /** Wall time of the solve and of the opencv.js load (fetch + init, usually done in the background at the 3rd view), ms. */
  solveMs: number;
  loadMs: number;
}

export type PageToCalWorker =
  /** wasmUrl: detector wasm (its findBlobs finds the dots); opencvUrl: opencv.js as a classic script, loaded on first need. */
  | { type: 'init'; wasmUrl: string; opencvUrl: string; grid: { cols: number; rows: number; spacingM: number }; maxBlurPx: number }
  | { type: 'stream'; readable: ReadableStream<VideoFrame> }
  | { type: 'bitmap'; bitmap: ImageBitmap; captureTimeMs: number }
  | { type: 'stopStream' }
  /** Auto-capture of sharp views in new poses on or off. */
  | { type: 'autoCapture'; on: boolean }
  /** Accept the current view now if the grid is found (even in a pose close to a captured one). */
  | { type: 'captureNow' }
  | { type: 'reset' }
  | { type: 'compute' };

export type CalWorkerToPage =
  | { type: 'ready' }
  /** Every processed frame: the grid or why not, and the views so far. */
  | {
      type: 'grid';
      width: number;
      height: number;
      ok: boolean;
      /** Sentence for the user when not ok ('' when ok), and the stable code. */
      reason: string;
      code: string;
      /** Dots found (all of them when ok, in grid order), px. */
      points: [number, number][];
      cols: number;
      blurPx: number | null;
      /** Why a found grid was not captured: 'blurred', 'moving', 'samePose', '' (captured or auto-capture off). */
      skip: string;
      captured: boolean;
      views: CalViewSummary[];
      coverage: CalCoverage;
      gridMs: number;
    }
  | { type: 'computing' }
  | { type: 'result'; result: CalResult }
  | { type: 'bitmapDone' }
  | { type: 'error'; message: string; fatal: boolean };
