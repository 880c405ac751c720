// The detector's public types: what detect(), findBlobs() and explain() return, their options, the Detector
// interface, and what each rejection code means.

import type { DetectorOptions, DetectorOptionsPatch } from './options.ts';
import type { IdFields } from './ids.ts';

/** Ellipse in pixels: semi-axes a >= b > 0, angle of the a axis from +u toward +v, radians in (-pi/2, pi/2]. */
export interface Ellipse {
  cx: number;
  cy: number;
  a: number;
  b: number;
  angle: number;
}

/** One detected marker; with options.ids (default on) also id (number | null = unknown), idConfidence, idReason, yaw, code. */
export interface Target extends IdFields {
  /** Sub-pixel ellipse of the black ring's outer edge (OpenCV pixel convention: pixel column i is centred at u = i). */
  outer: Ellipse;
  /** Sub-pixel ellipse of the white inner disc. */
  inner: Ellipse;
  /** Pixel count of the black ring segment. */
  outerPixels: number;
  /** Pixel count of the white disc segment. */
  innerPixels: number;
  /** Mean grey of the ring and of the disc segments, 0..255. */
  ringBrightness: number;
  discBrightness: number;
  /** Grey threshold the segmentation used, 0..255. */
  threshold: number;
  /** 0..1, higher = more marker-like (area ratio, edge fit, inliers, concentricity). */
  score: number;
  /** Bounding box of the ring segment, inclusive pixel indices. */
  bbox: { x0: number; y0: number; x1: number; y1: number };
  /** Edge blur estimate (Gaussian sigma equivalent of the 20-80% edge width), px. */
  blurSigmaPx: number;
  /** b/a of the inner ellipse seen in the frame where the outer one is a unit circle (1 = projected concentric circles). */
  innerRoundness: number;
}

export interface DetectionStats {
  width: number;
  height: number;
  /** Pixels whose class a flood fill evaluated (each at most four times, usually once). */
  pixelsVisited: number;
  /** Pixels labelled by fills. */
  pixelsFilled: number;
  /** Dark segments filled / reaching the inner-disc test / reaching refinement. */
  segments: number;
  candidates: number;
  refined: number;
  /** Per-stage wall time, ms: copy (frame into wasm), track (tracked targets), prescan (threshold map), scan (full scan incl. refinement), ids (ID decoding), total. */
  timingsMs: { total: number; copy: number; track: number; prescan: number; scan: number; ids: number };
  /** Whether the full-frame scan ran this frame. */
  fullScan: boolean;
  /** Tracks searched / found in their windows. */
  tracked: number;
  trackedFound: number;
  /** Tracks found by the fast path (refined from the predicted ellipses, no fills) / of those, refined a second time because the prediction was off by > 0.5 px. */
  trackedFast: number;
  trackedRefits: number;
  /** Candidate rejections by reason code (see README). */
  rejections: Record<number, number>;
}

export interface DetectionDebug {
  /** Local threshold per 16x16 block (row-major, blocksWide x blocksHigh); only after a full scan. */
  thresholdMap: Uint8Array;
  contrastMap: Uint8Array;
  blocksWide: number;
  blocksHigh: number;
  /** 1 where a pixel was labelled this frame by any fill, or (before a full scan after tracking) inside a target already found (packed width x height). */
  labelled: Uint8Array;
}

export interface DetectionResult {
  targets: Target[];
  stats: DetectionStats;
  debug?: DetectionDebug;
}

export interface Blob {
  /** Centre (sub-pixel: edge-refined ellipse centre when `refined`, else the pixel centroid). */
  cx: number;
  cy: number;
  pixels: number;
  /** Semi-axes and angle (edge fit when refined, else 2*sqrt(covariance eigenvalues)). */
  a: number;
  b: number;
  angle: number;
  /** Mean grey of the blob's pixels. */
  mean: number;
  bbox: { x0: number; y0: number; x1: number; y1: number };
  refined: boolean;
  threshold: number;
}

export interface FindBlobsOptions {
  /** true (default): dark blobs on a bright background; false: bright blobs. */
  dark?: boolean;
  /** Pixel-count range of reported blobs; default 8 .. 1/4 of the frame. */
  minPixels?: number;
  maxPixels?: number;
  /** 'auto' (default) = local threshold map; a number = one global grey threshold (pixels below are dark). */
  threshold?: 'auto' | number;
  /** Stop after this many blobs; default 4096. */
  maxBlobs?: number;
}

/** What `explain()` answers for one point: which test ended the segment nearest to it. */
export interface Explanation {
  /** Rejection code (README; `rejectionReasons`), -1 = the segment was accepted as a target, null = no segment near the point. */
  code: number | null;
  /** The code in words. */
  reason: string;
  /** Centroid of that dark segment and its radius (half its mean box side), px; null with no segment. */
  segment: { cx: number; cy: number; radiusPx: number } | null;
}

/** What each rejection code (stats.rejections, explain()) means. */
export const rejectionReasons: Readonly<Record<number, string>> = Object.freeze({
  [-1]: 'accepted',
  0: 'small',
  1: 'large',
  2: 'box',
  3: 'centre not white',
  4: 'disc not enclosed',
  5: 'coarse ratio',
  6: 'contrast',
  7: 'circularity',
  8: 'disc circularity',
  9: 'concentricity',
  10: 'outer inliers',
  11: 'inner inliers',
  12: 'outer RMS',
  13: 'inner RMS',
  14: 'ratio',
  15: 'refined concentricity',
  16: 'inner not similar',
  17: 'score',
  18: 'results full',
  19: 'cut by tracking window',
  20: 'outer edge',
  21: 'outer fit',
  22: 'inner edge',
  23: 'inner fit',
  24: 'dirty margin',
  25: 'duplicate',
  26: 'blurred letter',
});

export interface Detector {
  /** Finds every roundel in a luma plane; stride (bytes per row) defaults to width. */
  detect(luma: Uint8Array, width: number, height: number, stride?: number): DetectionResult;
  /** Same on RGBA pixels (converted to luma inside wasm, BT.601); strideBytes defaults to width*4. */
  detectRGBA(rgba: Uint8Array | Uint8ClampedArray, width: number, height: number, strideBytes?: number): DetectionResult;
  /** Dark (or bright) connected segments, e.g. the dots of a calibration grid. Does not touch tracking state. */
  findBlobs(luma: Uint8Array, width: number, height: number, stride?: number, opts?: FindBlobsOptions): Blob[];
  /**
   * Debugging aid: runs a cold full scan of the frame (tracking state untouched) and answers, for each point
   * (u, v) with its expected outer radius rPx, which test ended the dark segment nearest to it (by centroid
   * distance and size). At most 256 points.
   */
  explain(luma: Uint8Array, width: number, height: number, points: { u: number; v: number; rPx: number }[], stride?: number): Explanation[];
  /** Validates and applies options without re-creating the detector. */
  setOptions(o: DetectorOptionsPatch): void;
  readonly options: DetectorOptions;
  /** Forgets tracking state (the next frame is a cold full scan). */
  reset(): void;
  /** Bytes of wasm memory in use (grows only when the resolution does). */
  readonly memoryBytes: number;
  /**
   * The detector's own frame plane for a width x height frame, inside wasm memory, with room for a whole I420
   * frame: its length is at least `width * height + 2 * ceil(width / 2) * ceil(height / 2)`, the luma first
   * (stride = width), then space for the U and V planes. Write a frame there (e.g. `VideoFrame.copyTo(plane)`
   * of an I420 frame, whose default layout is exactly this) and pass this view to detect() to skip its copy;
   * the detector reads only the luma part and leaves the rest alone. A later call with another size, the
   * first detectRGBA() call, or an option that resizes memory (maxTargets) may grow wasm memory, which
   * detaches this view: ask again then.
   */
  frameBuffer(width: number, height: number): Uint8Array;
}
