import type { Blob, BlobFinder, Vec2, Vec3 } from './types.ts';

/** Options of the OpenCV asymmetric circles grid search. */
export interface GridOptions {
  /** Points per row (OpenCV patternSize.width), default 4. */
  cols: number;
  /** Rows (OpenCV patternSize.height), default 11. */
  rows: number;
  /** OpenCV spacing s, m: point (row i, col j) sits at ((2j + i mod 2)·s, i·s, 0); default 0.02. */
  spacingM: number;
  /**
   * Reject the view when the estimated edge blur (Gaussian sigma, px) exceeds max(this, 0.35 × dot radius); default 3.
   * The dot-relative part keeps sharp-enough high-resolution photos (big dots, soft pixels) usable. Raise it for soft lenses.
   */
  maxBlurPx: number;
  /** Smallest dot area accepted, px; default 12. Lower it only for far-away sheets (centres get noisier). */
  minDotPixels: number;
  /** Row stride of the luma buffer, bytes; default = width. */
  stride?: number;
}

export const defaultGridOptions: GridOptions = { cols: 4, rows: 11, spacingM: 0.02, maxBlurPx: 3, minDotPixels: 12 };

/** Why a view was not accepted; `reason` is a sentence a user can act on. */
export type GridRejectCode = 'noGrid' | 'partial' | 'ambiguous' | 'blurred' | 'tooSmall' | 'incomplete';

export interface GridQuality {
  /** Estimated Gaussian edge blur, px (≈0.8 for a sharp render). */
  blurPx: number;
  /** Median paper-minus-ink contrast at the dots, grey levels. */
  contrast: number;
  /** Median dot radius, px. */
  dotRadiusPx: number;
}

export interface GridFound {
  ok: true;
  /** Sub-pixel dot centres in OpenCV order: index i·cols + j for row i, column j. */
  imagePoints: Vec2[];
  /** ((2j + i mod 2)·s, i·s, 0), same order. */
  objectPoints: Vec3[];
  quality: GridQuality;
  /** Sum of dot areas weighted like the centroids, px², same order (used to estimate the printed dot size). */
  dotAreasPx: number[];
  timingsMs: { blobs: number; lattice: number; refine: number; total: number };
}

export interface GridRejected {
  ok: false;
  code: GridRejectCode;
  reason: string;
  /** Dots that were placed in the lattice before giving up (for drawing), px. */
  found: Vec2[];
  quality?: GridQuality;
  timingsMs: { blobs: number; lattice: number; refine: number; total: number };
}

export type GridResult = GridFound | GridRejected;

function checkInt(name: string, v: number, lo: number, hi: number): void {
  if (!Number.isInteger(v) || v < lo || v > hi) throw new Error(`${name}: expected an integer in ${lo}..${hi}, got ${String(v)}`);
}

/** Validates grid options, throwing an Error naming the bad option. */
export function resolveGridOptions(o: Partial<GridOptions> = {}): GridOptions {
  const r: GridOptions = { ...defaultGridOptions, ...o };
  checkInt('cols', r.cols, 2, 50);
  checkInt('rows', r.rows, 3, 50);
  if (!(typeof r.spacingM === 'number' && r.spacingM > 0 && r.spacingM < 10))
    throw new Error(`spacingM: expected a spacing in metres in (0, 10), got ${String(r.spacingM)}`);
  if (!(typeof r.maxBlurPx === 'number' && r.maxBlurPx > 0))
    throw new Error(`maxBlurPx: expected a positive number of pixels, got ${String(r.maxBlurPx)}`);
  if (!(typeof r.minDotPixels === 'number' && r.minDotPixels >= 1))
    throw new Error(`minDotPixels: expected a number >= 1, got ${String(r.minDotPixels)}`);
  return r;
}

/** OpenCV asymmetric-grid object points, row-major (i = row, j = column). */
export function asymmetricGridObjectPoints(rows: number, cols: number, spacingM: number): Vec3[] {
  const out: Vec3[] = [];
  for (let i = 0; i < rows; i++) for (let j = 0; j < cols; j++) out.push([(2 * j + (i % 2)) * spacingM, i * spacingM, 0]);
  return out;
}

interface Cand {
  x: number;
  y: number;
  r: number;
  blob: Blob;
}

/**
 * Finds the OpenCV asymmetric circles grid (dark dots on white) in a luma frame.
 * Dots come from `finder.findBlobs` (the detector's wasm labelling); the lattice is grown from an interior seed
 * along its two nearest-neighbour directions, matched to the rows × cols pattern (whatever lattice basis the growth
 * picked), and oriented so the sheet is seen from its printed side (object X right, Y down as printed, row 0 first).
 * Centres: intensity-weighted centroid (paper level minus pixel, over an elliptical window around the dot that is
 * shrunk until its rim is clean paper); if that lands > 0.3 px from the detector's edge-fitted centre, the edge fit
 * is kept. Under perspective a dot's centroid is not the image of its centre; the bias grows with
 * (dot radius / distance)² × tilt (a few hundredths of a px for 10 mm dots at 0.5 m) — `calibrateCamera` removes it
 * with `circleCentreBias`.
 */
export function findCircleGrid(
  finder: BlobFinder,
  luma: Uint8Array,
  width: number,
  height: number,
  options: Partial<GridOptions> = {},
): GridResult {
  const t0 = now();
  const o = resolveGridOptions(options);
  checkInt('width', width, 8, 16384);
  checkInt('height', height, 8, 16384);
  const stride = o.stride ?? width;
  if (!(luma instanceof Uint8Array) || luma.length < stride * (height - 1) + width) {
    throw new Error(
      `luma: expected a Uint8Array of at least ${stride * (height - 1) + width} bytes for ${width}x${height} (stride ${stride}), got ${luma?.length}`,
    );
  }
  const n = o.rows * o.cols;
  const blobs = finder.findBlobs(luma, width, height, stride, {
    dark: true,
    minPixels: o.minDotPixels,
    maxPixels: Math.floor((width * height) / (2 * n)),
    threshold: 'auto',
  });
  const t1 = now();
  const timings = () => ({ blobs: t1 - t0, lattice: tl - t1, refine: now() - tl, total: now() - t0 });
  let tl = t1;

  // Dot-like blobs: elliptical (filled fraction of the moment ellipse), not too elongated, not touching the border.
  const cands: Cand[] = [];
  let touching = 0;
  for (const b of blobs) {
    if (!(b.a > 0 && b.b > 0)) continue;
    const fill = b.pixels / (Math.PI * b.a * b.b);
    if (b.b / b.a < 0.2 || fill < 0.6 || fill > 1.4) continue;
    if (b.bbox.x0 <= 0 || b.bbox.y0 <= 0 || b.bbox.x1 >= width - 1 || b.bbox.y1 >= height - 1) {
      touching++;
      continue;
    }
    cands.push({ x: b.cx, y: b.cy, r: Math.sqrt(b.pixels / Math.PI), blob: b });
  }

  const lattice = growBest(cands, n, o.rows, o.cols, width, height);
  tl = now();
  const found = lattice ? [...lattice.labels.keys()].map((i) => [cands[i].x, cands[i].y] as Vec2) : [];
  const reject = (code: GridRejectCode, reason: string, quality?: GridQuality): GridRejected => ({
    ok: false,
    code,
    reason,
    found,
    quality,
    timingsMs: timings(),
  });

  // Blur is measured on the lattice dots when there are some, else on all dot-like blobs.
  const probe = lattice && lattice.labels.size >= 4 ? [...lattice.labels.keys()].map((i) => cands[i]) : cands;
  const quality = measureQuality(luma, width, height, stride, probe);

  const gridComplete = !!lattice && lattice.labels.size === n && !!lattice.match;
  // A failed search with soft edges is most likely caused by the blur, so say so at a lower blur level.
  const blurLimit = quality ? Math.max(o.maxBlurPx, 0.35 * quality.dotRadiusPx) : o.maxBlurPx;
  if (
    quality &&
    (quality.blurPx > blurLimit || (!gridComplete && !lattice?.cutByEdge && touching === 0 && quality.blurPx > 0.6 * blurLimit))
  ) {
    return reject(
      'blurred',
      `hold still — the image is blurred (edge blur ≈ ${quality.blurPx.toFixed(1)} px, limit ${blurLimit.toFixed(1)} px); steady the phone, add light or tap to focus`,
      quality,
    );
  }
  if (!lattice || lattice.labels.size < Math.min(6, n)) {
    if (touching > 0 && cands.length + touching >= n / 2)
      return reject('partial', 'the pattern is cut by the frame edge — move the sheet fully into view', quality);
    return reject('noGrid', `no dot grid found — show the whole ${o.cols} × ${o.rows} dot pattern to the camera`, quality);
  }
  const got = lattice.labels.size;
  if (lattice.conflict || got > n || (got === n && !lattice.match)) {
    return reject(
      'ambiguous',
      `found ${got} dots in a lattice, expected ${o.cols} × ${o.rows} = ${n} — check the cols/rows options and keep other dot patterns out of view`,
      quality,
    );
  }
  if (got < n) {
    if (lattice.cutByEdge || touching > 0)
      return reject(
        'partial',
        `the pattern is cut by the frame edge (${got} of ${n} dots visible) — move the sheet fully into view`,
        quality,
      );
    return reject(
      'incomplete',
      `found only ${got} of ${n} dots — avoid glare and shadows on the sheet and keep it flat and in focus`,
      quality,
    );
  }
  if (quality && quality.dotRadiusPx < 2)
    return reject(
      'tooSmall',
      `the dots are too small (radius ${quality.dotRadiusPx.toFixed(1)} px) — move the camera closer to the sheet`,
      quality,
    );

  const m = lattice.match!;
  const imagePoints: Vec2[] = new Array(n);
  const dotAreasPx: number[] = new Array(n);
  for (let k = 0; k < n; k++) {
    const c = cands[m.order[k]];
    const ref = refineCentre(luma, width, height, stride, c, cands, quality?.blurPx ?? 1);
    // A centroid far from the detector's edge-fitted centre means something dark reached into the window: trust the edges.
    const far = c.blob.refined !== false && Math.hypot(ref.x - c.x, ref.y - c.y) > 0.3;
    imagePoints[k] = far ? [c.x, c.y] : [ref.x, ref.y];
    dotAreasPx[k] = ref.area;
  }
  return {
    ok: true,
    imagePoints,
    objectPoints: asymmetricGridObjectPoints(o.rows, o.cols, o.spacingM),
    quality: quality!,
    dotAreasPx,
    timingsMs: timings(),
  };
}

const perf = (globalThis as { performance?: { now(): number } }).performance;
function now(): number {
  return perf ? perf.now() : Date.now();
}

interface Lattice {
  labels: Map<number, [number, number]>; // candidate index → lattice coords (p, q)
  nnDist: Map<number, number>;
  conflict: boolean;
  cutByEdge: boolean;
  match?: { order: number[] };
}

/** k nearest neighbours (indices) of every candidate among size-compatible candidates. */
function nearest(cands: Cand[], k: number): number[][] {
  const out: number[][] = [];
  for (let i = 0; i < cands.length; i++) {
    const best: { j: number; d: number }[] = [];
    const a = cands[i];
    for (let j = 0; j < cands.length; j++) {
      if (j === i) continue;
      const b = cands[j];
      const ratio = a.r > b.r ? a.r / b.r : b.r / a.r;
      if (ratio > 1.8) continue;
      const d = (a.x - b.x) ** 2 + (a.y - b.y) ** 2;
      if (best.length < k || d < best[best.length - 1].d) {
        best.push({ j, d });
        best.sort((p, q) => p.d - q.d);
        if (best.length > k) best.pop();
      }
    }
    out.push(best.map((b) => b.j));
  }
  return out;
}

/** Seeds: candidates whose 4 nearest neighbours form two opposite pairs (an interior lattice point). */
function seedBasis(cands: Cand[], i: number, nn: number[]): [Vec2, Vec2] | null {
  if (nn.length < 4) return null;
  const c = cands[i];
  const v = nn.slice(0, 4).map((j) => [cands[j].x - c.x, cands[j].y - c.y] as Vec2);
  const len = v.map((w) => Math.hypot(w[0], w[1]));
  if (Math.max(...len) > 2.2 * Math.min(...len)) return null;
  // pair each vector with its most opposite partner
  const used = new Set<number>();
  const pairs: [number, number][] = [];
  for (let a = 0; a < 4; a++) {
    if (used.has(a)) continue;
    let best = -1,
      bestS = Infinity;
    for (let b = 0; b < 4; b++) {
      if (b === a || used.has(b)) continue;
      const s = Math.hypot(v[a][0] + v[b][0], v[a][1] + v[b][1]) / Math.max(len[a], len[b]);
      if (s < bestS) {
        bestS = s;
        best = b;
      }
    }
    if (best < 0 || bestS > 0.3) return null;
    used.add(a);
    used.add(best);
    pairs.push([a, best]);
  }
  if (pairs.length !== 2) return null;
  const e1 = v[pairs[0][0]],
    e2 = v[pairs[1][0]];
  const sin = Math.abs(e1[0] * e2[1] - e1[1] * e2[0]) / (Math.hypot(...e1) * Math.hypot(...e2));
  if (sin < 0.35) return null;
  return [e1, e2];
}

function growBest(cands: Cand[], n: number, rows: number, cols: number, width: number, height: number): Lattice | null {
  if (cands.length < 4) return null;
  const nn = nearest(cands, 6);
  const seeds: { i: number; basis: [Vec2, Vec2] }[] = [];
  for (let i = 0; i < cands.length; i++) {
    const b = seedBasis(cands, i, nn[i]);
    if (b) seeds.push({ i, basis: b });
  }
  if (seeds.length === 0) return null;
  // Try seeds nearest the centroid of all seeds first: they most likely sit inside the grid.
  let mx = 0,
    my = 0;
  for (const s of seeds) {
    mx += cands[s.i].x;
    my += cands[s.i].y;
  }
  mx /= seeds.length;
  my /= seeds.length;
  seeds.sort((a, b) => (cands[a.i].x - mx) ** 2 + (cands[a.i].y - my) ** 2 - ((cands[b.i].x - mx) ** 2 + (cands[b.i].y - my) ** 2));
  let best: Lattice | null = null;
  const tried = new Set<number>();
  for (const s of seeds) {
    if (tried.has(s.i)) continue;
    if (tried.size >= 12) break;
    const lat = grow(cands, s.i, s.basis, width, height);
    for (const k of lat.labels.keys()) tried.add(k);
    if (lat.labels.size === n && !lat.conflict) {
      const m = matchPattern(cands, lat.labels, rows, cols);
      if (m) {
        lat.match = m;
        return lat;
      }
    }
    if (!best || lat.labels.size > best.labels.size) best = lat;
  }
  return best;
}

/** Breadth-first growth of the lattice from a seed; the local basis follows the perspective step by step. */
function grow(cands: Cand[], seed: number, basis: [Vec2, Vec2], imageW: number, imageH: number): Lattice {
  const labels = new Map<number, [number, number]>();
  const at = new Map<string, number>();
  const bases = new Map<number, [Vec2, Vec2]>();
  const nnDist = new Map<number, number>();
  const key = (p: number, q: number) => `${p},${q}`;
  labels.set(seed, [0, 0]);
  at.set(key(0, 0), seed);
  bases.set(seed, basis);
  const queue = [seed];
  let conflict = false,
    cutByEdge = false;
  const dirs: [number, number][] = [
    [1, 0],
    [-1, 0],
    [0, 1],
    [0, -1],
  ];
  const taken = new Set<number>([seed]);
  while (queue.length) {
    const i = queue.shift()!;
    const [p, q] = labels.get(i)!;
    const [e1, e2] = bases.get(i)!;
    const P = cands[i];
    for (const [dp, dq] of dirs) {
      const tk = key(p + dp, q + dq);
      const back = at.get(key(p - dp, q - dq));
      let px: number, py: number;
      if (back !== undefined) {
        px = 2 * P.x - cands[back].x;
        py = 2 * P.y - cands[back].y;
      } else {
        px = P.x + dp * e1[0] + dq * e2[0];
        py = P.y + dp * e1[1] + dq * e2[1];
      }
      const step = Math.hypot(px - P.x, py - P.y);
      let bj = -1,
        bd = (0.3 * step) ** 2;
      for (let j = 0; j < cands.length; j++) {
        const d = (cands[j].x - px) ** 2 + (cands[j].y - py) ** 2;
        if (d < bd && j !== i) {
          const ratio = cands[j].r > P.r ? cands[j].r / P.r : P.r / cands[j].r;
          if (ratio < 1.6) {
            bd = d;
            bj = j;
          }
        }
      }
      const existing = at.get(tk);
      if (bj < 0) {
        if (existing === undefined && (px < P.r || py < P.r || px > imageW - 1 - P.r || py > imageH - 1 - P.r)) cutByEdge = true;
        continue;
      }
      const actual = Math.hypot(cands[bj].x - P.x, cands[bj].y - P.y);
      const prev = nnDist.get(i);
      nnDist.set(i, prev === undefined ? actual : Math.min(prev, actual));
      if (existing !== undefined) {
        if (existing !== bj) conflict = true;
        continue;
      }
      if (taken.has(bj)) {
        conflict = true;
        continue;
      }
      const v: Vec2 = [(cands[bj].x - P.x) * (dp + dq), (cands[bj].y - P.y) * (dp + dq)];
      const nb: [Vec2, Vec2] = dp !== 0 ? [v, e2] : [e1, v];
      labels.set(bj, [p + dp, q + dq]);
      at.set(tk, bj);
      bases.set(bj, nb);
      taken.add(bj);
      queue.push(bj);
    }
  }
  return { labels, nnDist, conflict, cutByEdge };
}

/**
 * Maps lattice coords (p, q) — in whatever basis the growth happened to pick — to the pattern's (x, y) =
 * (2j + i mod 2, i): tries every basis of the checkerboard sub-lattice with small entries (this covers the 8 lattice
 * symmetries), translates, and requires exactly the rows × cols pattern. Among the fits, the one seen from the printed
 * side (positive orientation) wins; ties (even row counts are 180°-symmetric) go to the labelling whose first dot is
 * highest in the image, then leftmost.
 */
function matchPattern(cands: Cand[], labels: Map<number, [number, number]>, rows: number, cols: number): { order: number[] } | null {
  const entries = [...labels.entries()];
  const n = rows * cols;
  const options: { order: number[]; first: Vec2 }[] = [];
  for (const b1 of SUBLATTICE)
    for (const b2 of SUBLATTICE) {
      const det = b1[0] * b2[1] - b1[1] * b2[0];
      if (det !== 2 && det !== -2) continue;
      let minX = Infinity,
        minY = Infinity;
      const xy = entries.map(([, [p, q]]) => {
        const x = p * b1[0] + q * b2[0],
          y = p * b1[1] + q * b2[1];
        if (x < minX) minX = x;
        if (y < minY) minY = y;
        return [x, y] as Vec2;
      });
      if (((minX + minY) & 1) !== 0) continue; // row 0 must start at x = 0
      const order = new Array<number>(n).fill(-1);
      let ok = true;
      for (let k = 0; k < xy.length; k++) {
        const x = xy[k][0] - minX,
          y = xy[k][1] - minY;
        if (y >= rows || ((x - (y % 2)) & 1) !== 0) {
          ok = false;
          break;
        }
        const j = (x - (y % 2)) / 2;
        if (j >= cols) {
          ok = false;
          break;
        }
        const idx = y * cols + j;
        if (order[idx] !== -1) {
          ok = false;
          break;
        }
        order[idx] = entries[k][0];
      }
      if (!ok || order.includes(-1)) continue;
      if (orientation(cands, order, rows, cols) <= 0) continue;
      options.push({ order, first: [cands[order[0]].x, cands[order[0]].y] });
    }
  if (!options.length) return null;
  options.sort((a, b) => a.first[1] - b.first[1] || a.first[0] - b.first[0]);
  return { order: options[0].order };
}

/** Non-zero vectors of the sub-lattice {x + y even} with |x|, |y| <= 3: candidate images of the growth basis. */
const SUBLATTICE: Vec2[] = [];
for (let x = -3; x <= 3; x++) for (let y = -3; y <= 3; y++) if ((x || y) && ((x + y) & 1) === 0) SUBLATTICE.push([x, y]);

/** Sign of the image orientation of the object axes (X = along a row, Y = down the rows): > 0 when seen from the front. */
function orientation(cands: Cand[], order: number[], rows: number, cols: number): number {
  const o = cands[order[0]];
  const xEnd = cands[order[cols - 1]]; // row 0, last column: +X direction
  const yEnd = cands[order[(rows - 1 - ((rows - 1) % 2)) * cols]]; // last even row, column 0: +Y direction
  const ax = [xEnd.x - o.x, xEnd.y - o.y],
    ay = [yEnd.x - o.x, yEnd.y - o.y];
  return ax[0] * ay[1] - ax[1] * ay[0];
}

/** Edge blur, contrast and dot size measured around up to 16 dots (median over dots). */
function measureQuality(luma: Uint8Array, width: number, height: number, stride: number, all: Cand[]): GridQuality | undefined {
  const blur: number[] = [],
    contrast: number[] = [],
    radius: number[] = [];
  const step = Math.max(1, Math.floor(all.length / 16));
  for (let k = 0; k < all.length; k += step) {
    const d = all[k];
    const h = Math.ceil(Math.min(Math.max(d.r * 2 + 4, d.r + 12), 4.2 * d.r)),
      h2 = h * h,
      hin2 = (h - 1.5) ** 2,
      r2 = d.r * d.r,
      g2 = (d.r * 1.6 + 3) ** 2;
    const x0 = Math.max(1, Math.floor(d.x - h)),
      x1 = Math.min(width - 2, Math.ceil(d.x + h));
    const y0 = Math.max(1, Math.floor(d.y - h)),
      y1 = Math.min(height - 2, Math.ceil(d.y + h));
    let lo = 255,
      gmax2 = 0,
      rn = 0;
    for (let y = y0; y <= y1; y++) {
      const dy2 = (y - d.y) * (y - d.y),
        row = y * stride;
      for (let x = x0; x <= x1; x++) {
        const rr = (x - d.x) * (x - d.x) + dy2;
        const v = luma[row + x];
        if (rr <= r2 && v < lo) lo = v;
        if (rr > hin2 && rr <= h2) RING[rn++] = v;
        if (rr <= g2) {
          const gx = luma[row + x + 1] - luma[row + x - 1],
            gy = luma[row + stride + x] - luma[row - stride + x];
          const g = gx * gx + gy * gy;
          if (g > gmax2) gmax2 = g;
        }
      }
    }
    if (!rn || gmax2 <= 0) continue;
    const paper = medianOfBuffer(rn);
    const c = paper - lo;
    if (c <= 0) continue;
    // Second radial moment of (paper - I): (a² + b²)/4 for a sharp ellipse, plus 2σ² of blur. The ink contrast is
    // taken as at least 0.7 × paper so small blurred dots (whose cores never reach ink) still show their blur.
    // Unclamped weights against the rim mean, so background noise averages out instead of inflating the moment.
    let rimSum = 0;
    for (let i = 0; i < rn; i++) rimSum += RING[i];
    const rimMean = rimSum / rn;
    let m = 0,
      mx = 0,
      my = 0,
      mrr = 0;
    for (let y = y0; y <= y1; y++) {
      const row = y * stride;
      for (let x = x0; x <= x1; x++) {
        if ((x - d.x) * (x - d.x) + (y - d.y) * (y - d.y) > h2) continue;
        const w = rimMean - luma[row + x];
        m += w;
        mx += w * x;
        my += w * y;
        mrr += w * (x * x + y * y);
      }
    }
    let sigmaMoments = 0;
    if (m > 0) {
      const cx = mx / m,
        cy = my / m;
      const mu2 = mrr / m - cx * cx - cy * cy - 1 / 6; // minus the pixel's own box variance (2 × 1/12)
      const c0 = Math.max(c, 0.7 * paper);
      const area = m / c0;
      sigmaMoments = Math.sqrt(Math.max(0, (mu2 - area / (2 * Math.PI)) / 2));
    }
    const sigmaGradient = c / (Math.sqrt(2 * Math.PI) * (Math.sqrt(gmax2) / 2));
    contrast.push(c);
    radius.push(d.r);
    blur.push(Math.max(sigmaGradient, sigmaMoments));
  }
  if (!blur.length) return undefined;
  return { blurPx: median(blur), contrast: median(contrast), dotRadiusPx: median(radius) };
}

/** Scratch buffer for rim samples; grey levels, so a histogram gives the median. */
const RING = new Uint8Array(1 << 16);
const HIST = new Uint32Array(256);
function medianOfBuffer(n: number): number {
  HIST.fill(0);
  for (let i = 0; i < n; i++) HIST[RING[i]]++;
  let acc = 0;
  const half = n >> 1;
  for (let v = 0; v < 256; v++) {
    acc += HIST[v];
    if (acc > half) return v;
  }
  return 255;
}

function median(a: number[]): number {
  const s = [...a].sort((x, y) => x - y);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
}

/**
 * Intensity-weighted centroid over an elliptical window around the dot (its moment ellipse grown by a margin for the
 * blur, shrunk until no neighbouring dot reaches in): weight = paper level − pixel (clamped at 0), paper level =
 * median of the window's rim. Linear in the pixel values, so symmetric blur does not move it. Two iterations.
 */
function refineCentre(
  luma: Uint8Array,
  width: number,
  height: number,
  stride: number,
  c: Cand,
  others: Cand[],
  blurPx: number,
): { x: number; y: number; area: number } {
  let x = c.x,
    y = c.y,
    area = Math.PI * c.r * c.r;
  const a = Math.max(c.blob.a, 1),
    b = Math.max(Math.min(c.blob.b, a), 1);
  const cos = Math.cos(c.blob.angle),
    sin = Math.sin(c.blob.angle);
  // Window with margin m: q(dx, dy) = al·dx² + be·dx·dy + ga·dy² <= 1.
  const form = (m: number) => {
    const iA = 1 / ((a + m) * (a + m)),
      iB = 1 / ((b + m) * (b + m));
    return {
      al: cos * cos * iA + sin * sin * iB,
      be: 2 * cos * sin * (iA - iB),
      ga: sin * sin * iA + cos * cos * iB,
      hx: Math.sqrt((a + m) ** 2 * cos * cos + (b + m) ** 2 * sin * sin),
      hy: Math.sqrt((a + m) ** 2 * sin * sin + (b + m) ** 2 * cos * cos),
      qin: ((b + m - 1.5) / (b + m)) ** 2,
    };
  };
  let m = 3 * blurPx + 2;
  const reach = 2 * (a + m) + 2;
  const near = others.filter((o) => o !== c && Math.abs(o.x - c.x) < reach + o.r && Math.abs(o.y - c.y) < reach + o.r);
  const clear = (mm: number) => {
    const f = form(mm);
    return near.every((o) => {
      const d = Math.hypot(o.x - c.x, o.y - c.y);
      const k = Math.max(0, (d - o.r - 1) / d); // nearest point of the neighbour's dot toward us
      const dx = (o.x - c.x) * k,
        dy = (o.y - c.y) * k;
      return f.al * dx * dx + f.be * dx * dy + f.ga * dy * dy > 1;
    });
  };
  while (m > 1 && !clear(m)) m -= 0.5;
  // Rim samples of the window with margin mm centred at (cx0, cy0) into RING; returns their count.
  const rimOf = (mm: number, cx0: number, cy0: number): number => {
    const f = form(mm);
    const x0 = Math.max(0, Math.floor(cx0 - f.hx)),
      x1 = Math.min(width - 1, Math.ceil(cx0 + f.hx));
    const y0 = Math.max(0, Math.floor(cy0 - f.hy)),
      y1 = Math.min(height - 1, Math.ceil(cy0 + f.hy));
    let rn = 0;
    for (let yy = y0; yy <= y1; yy++) {
      const row = yy * stride,
        dy = yy - cy0,
        gy = f.ga * dy * dy,
        by = f.be * dy;
      for (let xx = x0; xx <= x1; xx++) {
        const dx = xx - cx0,
          d = f.al * dx * dx + by * dx + gy;
        if (d <= 1 && d > f.qin) RING[rn++] = luma[row + xx];
      }
    }
    return rn;
  };
  // Shrink the window while its rim is not clean paper (the sheet's edge, a shadow or another dot reaches in).
  let paper = -1;
  for (; m >= 1; m -= 0.5) {
    const rn = rimOf(m, x, y);
    if (!rn) continue;
    paper = medianOfBuffer(rn);
    const dark = paper - 0.3 * Math.max(1, paper - c.blob.mean);
    let bad = 0;
    for (let i = 0; i < rn; i++) if (RING[i] < dark) bad++;
    if (bad <= 0.03 * rn) break;
  }
  if (m < 1) m = 1;
  const f = form(m);
  for (let it = 0; it < 2; it++) {
    if (it > 0 || paper < 0) {
      const rn = rimOf(m, x, y);
      if (!rn) break;
      paper = medianOfBuffer(rn);
    }
    const x0 = Math.max(0, Math.floor(x - f.hx)),
      x1 = Math.min(width - 1, Math.ceil(x + f.hx));
    const y0 = Math.max(0, Math.floor(y - f.hy)),
      y1 = Math.min(height - 1, Math.ceil(y + f.hy));
    let sw = 0,
      sx = 0,
      sy = 0,
      lo = 255;
    for (let yy = y0; yy <= y1; yy++) {
      const row = yy * stride,
        dy = yy - y,
        gy = f.ga * dy * dy,
        by = f.be * dy;
      for (let xx = x0; xx <= x1; xx++) {
        const dx = xx - x;
        if (f.al * dx * dx + by * dx + gy > 1) continue;
        const v = luma[row + xx];
        if (v < lo) lo = v;
        const w = paper - v;
        if (w > 0) {
          sw += w;
          sx += w * xx;
          sy += w * yy;
        }
      }
    }
    if (!(sw > 0)) break;
    x = sx / sw;
    y = sy / sw;
    area = paper > lo ? sw / (paper - lo) : area;
  }
  return { x, y, area };
}
