export type Vec2 = [number, number];
export type Vec3 = [number, number, number];

/** OpenCV pinhole camera with 5-coefficient distortion; pixel centres at integer (u, v), origin top-left. */
export interface CameraModel {
  width: number; height: number;
  fx: number; fy: number; cx: number; cy: number;
  k1: number; k2: number; p1: number; p2: number; k3: number;
}

/** A dark blob as returned by the detector's `findBlobs()` (moment ellipse semi-axes a >= b, px). */
export interface Blob {
  cx: number; cy: number; pixels: number; a: number; b: number; angle: number; mean: number;
  bbox: { x0: number; y0: number; x1: number; y1: number };
  /** true when (cx, cy) comes from an edge fit rather than the pixel centroid. */
  refined?: boolean;
}

/** Anything that finds dark blobs in a luma frame — the detector (`createDetector(...)`) in production. */
export interface BlobFinder {
  findBlobs(luma: Uint8Array, width: number, height: number, stride?: number,
    opts?: { dark?: boolean; minPixels?: number; maxPixels?: number; threshold?: 'auto' | number }): Blob[];
}
