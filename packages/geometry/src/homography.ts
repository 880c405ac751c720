// Planar mode: image ↔ floor homographies (normalized DLT) and the four-marker floor frame.
import type { CameraModel, Vec2 } from './types.ts';
import { undistortPixelToPixel } from './camera.ts';
import { eigenSymmetric, invert3, type Mat3 } from './linalg.ts';

export { invert3 };

function checkPoints(pts: Vec2[], name: string): void {
  if (!Array.isArray(pts)) throw new Error(`${name} must be an array of [x, y] points`);
  pts.forEach((p, i) => {
    if (!Array.isArray(p) || p.length < 2 || !Number.isFinite(p[0]) || !Number.isFinite(p[1])) {
      throw new Error(`${name}[${i}] must be a pair of finite numbers (got ${JSON.stringify(p)})`);
    }
  });
}

/** Hartley normalization: translate to the centroid, scale to mean distance √2. Returns T (row-major 3x3). */
function normalizer(pts: Vec2[]): Mat3 {
  let mx = 0;
  let my = 0;
  for (const p of pts) {
    mx += p[0];
    my += p[1];
  }
  mx /= pts.length;
  my /= pts.length;
  let md = 0;
  for (const p of pts) md += Math.hypot(p[0] - mx, p[1] - my);
  md /= pts.length;
  if (!(md > 0)) throw new Error('homographyDLT: points are all identical');
  const s = Math.SQRT2 / md;
  return [s, 0, -s * mx, 0, s, -s * my, 0, 0, 1];
}

/** Applies a 3x3 homography (row-major) to a point: (x, y) → (x', y') after dividing by w. */
export function applyHomography(H: Mat3, p: Vec2): Vec2 {
  const w = H[6] * p[0] + H[7] * p[1] + H[8];
  return [(H[0] * p[0] + H[1] * p[1] + H[2]) / w, (H[3] * p[0] + H[4] * p[1] + H[5]) / w];
}

/**
 * Homography H with dst ≈ H·src from >= 4 point pairs (normalized DLT: Hartley normalization, then the eigenvector of
 * AᵀA with the smallest eigenvalue). Returns 3x3 row-major scaled so H[8] = 1 (or unit norm if H[8] ≈ 0).
 * Throws if there are fewer than 4 pairs or the configuration is degenerate (3 of 4 collinear, repeated points).
 */
export function homographyDLT(src: Vec2[], dst: Vec2[]): Mat3 {
  checkPoints(src, 'src');
  checkPoints(dst, 'dst');
  if (src.length !== dst.length)
    throw new Error(`homographyDLT: src and dst must have the same length (got ${src.length} and ${dst.length})`);
  if (src.length < 4) throw new Error(`homographyDLT: need at least 4 point pairs (got ${src.length})`);
  const Ts = normalizer(src);
  const Td = normalizer(dst);
  const ata = new Array<number>(81).fill(0);
  const addRow = (r: number[]) => {
    for (let i = 0; i < 9; i++) {
      if (r[i] === 0) continue;
      for (let j = 0; j < 9; j++) ata[i * 9 + j] += r[i] * r[j];
    }
  };
  for (let k = 0; k < src.length; k++) {
    const [x, y] = applyHomography(Ts, src[k]);
    const [u, v] = applyHomography(Td, dst[k]);
    addRow([x, y, 1, 0, 0, 0, -u * x, -u * y, -u]);
    addRow([0, 0, 0, x, y, 1, -v * x, -v * y, -v]);
  }
  const { values, vectors } = eigenSymmetric(ata, 9);
  if (!(values[7] > 1e-10 * values[0])) throw new Error('homographyDLT: degenerate point configuration (collinear or repeated points)');
  const Hn: Mat3 = [];
  for (let i = 0; i < 9; i++) Hn.push(vectors[i * 9 + 8]);
  // H = Td⁻¹ · Hn · Ts
  const Tdi = invert3(Td);
  const tmp = new Array<number>(9).fill(0);
  const H = new Array<number>(9).fill(0);
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) tmp[i * 3 + j] += Tdi[i * 3 + k] * Hn[k * 3 + j];
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) H[i * 3 + j] += tmp[i * 3 + k] * Ts[k * 3 + j];
  let fro = 0;
  for (const v of H) fro += v * v;
  fro = Math.sqrt(fro);
  const s = Math.abs(H[8]) > 1e-12 * fro ? H[8] : fro;
  return H.map((v) => v / s);
}

export interface FloorPlane {
  /** Homography from UNDISTORTED image pixels to floor metres (x along image u, y along image −v). */
  H: Mat3;
  /** Indices into the input of the markers used as (0,0), (W,0), (0,H), (W,H). */
  order: [number, number, number, number];
  /** Undistorted pixel → floor (x, y) metres. */
  toFloor(p: Vec2): Vec2;
}

/**
 * Floor frame from the four outermost markers (undistorted pixels): the marker maximising −u+v is (0,0), +u+v is (W,0),
 * −u−v is (0,H), +u−v is (W,H). Extra markers are ignored. Throws if four distinct corners cannot be picked.
 */
export function planeFromFourMarkers(pixelsUndistorted: Vec2[], widthM: number, heightM: number): FloorPlane {
  checkPoints(pixelsUndistorted, 'pixelsUndistorted');
  if (pixelsUndistorted.length < 4) throw new Error(`planeFromFourMarkers: need at least 4 markers (got ${pixelsUndistorted.length})`);
  if (!(widthM > 0) || !Number.isFinite(widthM)) throw new Error(`widthM must be a finite number > 0 metres (got ${widthM})`);
  if (!(heightM > 0) || !Number.isFinite(heightM)) throw new Error(`heightM must be a finite number > 0 metres (got ${heightM})`);
  const argmax = (f: (p: Vec2) => number): number => {
    let best = 0;
    for (let i = 1; i < pixelsUndistorted.length; i++) if (f(pixelsUndistorted[i]) > f(pixelsUndistorted[best])) best = i;
    return best;
  };
  const order: [number, number, number, number] = [
    argmax((p) => -p[0] + p[1]),
    argmax((p) => p[0] + p[1]),
    argmax((p) => -p[0] - p[1]),
    argmax((p) => p[0] - p[1]),
  ];
  if (new Set(order).size !== 4)
    throw new Error('planeFromFourMarkers: could not pick four distinct corner markers (they must form a convex quadrilateral)');
  const floor: Vec2[] = [
    [0, 0],
    [widthM, 0],
    [0, heightM],
    [widthM, heightM],
  ];
  const H = homographyDLT(
    order.map((i) => pixelsUndistorted[i]),
    floor,
  );
  return { H, order, toFloor: (p: Vec2) => applyHomography(H, p) };
}

/** Distorted pixel (u, v) → floor metres: undistorts with cam (skip with null for already undistorted pixels), then applies H. */
export function imageToFloor(cam: CameraModel | null, H: Mat3, u: number, v: number): Vec2 {
  const p: Vec2 = cam ? undistortPixelToPixel(cam, u, v) : [u, v];
  return applyHomography(H, p);
}
