// The camera and vector types are geometry's (one definition).
export type { CameraModel, Vec2, Vec3 } from '@roundel/geometry';

/** A dark blob as returned by the detector's `findBlobs()` (moment ellipse semi-axes a >= b, px). */
export interface Blob {
  cx: number;
  cy: number;
  pixels: number;
  a: number;
  b: number;
  angle: number;
  mean: number;
  bbox: { x0: number; y0: number; x1: number; y1: number };
  /** true when (cx, cy) comes from an edge fit rather than the pixel centroid. */
  refined?: boolean;
}

/** Anything that finds dark blobs in a luma frame — the detector (`createDetector(...)`) in production. */
export interface BlobFinder {
  findBlobs(
    luma: Uint8Array,
    width: number,
    height: number,
    stride?: number,
    opts?: { dark?: boolean; minPixels?: number; maxPixels?: number; threshold?: 'auto' | number },
  ): Blob[];
}
