import type { Vec2 } from './types.ts';
import type { Rng } from './random.ts';

/** Multiplies by a linear illumination ramp from `fromGain` to `toGain` along direction `angleRad` (0 = left → right). */
export function applyLinearGradient(img: Float32Array, w: number, h: number, fromGain: number, toGain: number, angleRad = 0): void {
  const dx = Math.cos(angleRad),
    dy = Math.sin(angleRad);
  // Project the four corners to find the ramp's extent.
  const ps = [0, (w - 1) * dx, (h - 1) * dy, (w - 1) * dx + (h - 1) * dy];
  const lo = Math.min(...ps),
    hi = Math.max(...ps),
    span = hi - lo || 1;
  for (let j = 0; j < h; j++)
    for (let i = 0; i < w; i++) {
      const t = (i * dx + j * dy - lo) / span;
      img[j * w + i] *= fromGain + (toGain - fromGain) * t;
    }
}

/** Multiplies by a radial illumination: `centreGain` at `centrePx`, `edgeGain` at distance `radiusPx` and beyond (smooth). */
export function applyRadialLight(
  img: Float32Array,
  w: number,
  h: number,
  centrePx: Vec2,
  radiusPx: number,
  centreGain: number,
  edgeGain: number,
): void {
  for (let j = 0; j < h; j++)
    for (let i = 0; i < w; i++) {
      const r = Math.min(1, Math.hypot(i - centrePx[0], j - centrePx[1]) / radiusPx);
      const s = r * r * (3 - 2 * r);
      img[j * w + i] *= centreGain + (edgeGain - centreGain) * s;
    }
}

/** Vignetting: multiplies by 1 - strength·(d / halfDiagonal)², d from (cx, cy); clamped at 0. */
export function applyVignette(img: Float32Array, w: number, h: number, strength: number, cx: number, cy: number): void {
  const r2max = (w / 2) ** 2 + (h / 2) ** 2;
  for (let j = 0; j < h; j++)
    for (let i = 0; i < w; i++) {
      const f = 1 - (strength * ((i - cx) ** 2 + (j - cy) ** 2)) / r2max;
      img[j * w + i] *= f > 0 ? f : 0;
    }
}

function convolveRows(src: Float32Array, dst: Float32Array, w: number, h: number, k: Float64Array, r: number): void {
  const n = 2 * r + 1;
  for (let j = 0; j < h; j++) {
    const row = j * w;
    for (let i = 0; i < w; i++) {
      let s = 0;
      if (i >= r && i < w - r) {
        const o = row + i - r;
        for (let q = 0; q < n; q++) s += k[q] * src[o + q];
      } else {
        for (let q = -r; q <= r; q++) {
          let x = i + q;
          x = x < 0 ? 0 : x >= w ? w - 1 : x;
          s += k[q + r] * src[row + x];
        }
      }
      dst[row + i] = s;
    }
  }
}

function convolveCols(src: Float32Array, dst: Float32Array, w: number, h: number, k: Float64Array, r: number): void {
  const n = 2 * r + 1;
  const offs = new Int32Array(n);
  for (let j = 0; j < h; j++) {
    for (let q = 0; q < n; q++) {
      let y = j + q - r;
      y = y < 0 ? 0 : y >= h ? h - 1 : y;
      offs[q] = y * w;
    }
    const drow = j * w;
    for (let i = 0; i < w; i++) {
      let s = 0;
      for (let q = 0; q < n; q++) s += k[q] * src[offs[q] + i];
      dst[drow + i] = s;
    }
  }
}

/** Separable Gaussian blur, radius ceil(3σ), edges clamped; in place. */
export function gaussianBlur(img: Float32Array, w: number, h: number, sigmaPx: number): void {
  if (!(sigmaPx > 0)) return;
  const r = Math.max(1, Math.ceil(3 * sigmaPx));
  const k = new Float64Array(2 * r + 1);
  let sum = 0;
  for (let q = -r; q <= r; q++) sum += k[q + r] = Math.exp(-(q * q) / (2 * sigmaPx * sigmaPx));
  for (let q = 0; q < k.length; q++) k[q] /= sum;
  const tmp = new Float32Array(img.length);
  convolveRows(img, tmp, w, h, k, r);
  convolveCols(tmp, img, w, h, k, r);
}

/** Linear motion blur: average along the segment from -(dx, dy)/2 to +(dx, dy)/2 px (sub-pixel, bilinear splat kernel); in place. */
export function lineMotionBlur(img: Float32Array, w: number, h: number, dxPx: number, dyPx: number): void {
  const len = Math.hypot(dxPx, dyPx);
  if (!(len > 1e-6)) return;
  const n = Math.ceil(len * 4) + 1;
  const kmap = new Map<string, number>();
  for (let s = 0; s < n; s++) {
    const t = n === 1 ? 0 : s / (n - 1) - 0.5;
    const x = t * dxPx,
      y = t * dyPx;
    const x0 = Math.floor(x),
      y0 = Math.floor(y),
      fx = x - x0,
      fy = y - y0;
    const add = (ox: number, oy: number, wgt: number): void => {
      if (wgt <= 0) return;
      const key = `${ox},${oy}`;
      kmap.set(key, (kmap.get(key) ?? 0) + wgt / n);
    };
    add(x0, y0, (1 - fx) * (1 - fy));
    add(x0 + 1, y0, fx * (1 - fy));
    add(x0, y0 + 1, (1 - fx) * fy);
    add(x0 + 1, y0 + 1, fx * fy);
  }
  const taps = [...kmap.entries()].map(([key, wgt]) => {
    const [ox, oy] = key.split(',').map(Number);
    return { ox, oy, wgt };
  });
  const src = img.slice();
  img.fill(0);
  for (const { ox, oy, wgt } of taps) {
    for (let j = 0; j < h; j++) {
      let y = j + oy;
      y = y < 0 ? 0 : y >= h ? h - 1 : y;
      const srow = y * w,
        drow = j * w;
      for (let i = 0; i < w; i++) {
        let x = i + ox;
        x = x < 0 ? 0 : x >= w ? w - 1 : x;
        img[drow + i] += wgt * src[srow + x];
      }
    }
  }
}

let gaussTable: Float32Array | null = null;

/** 65536 standard-normal quantiles; indexing it with uniform 16-bit random numbers gives fast, deterministic Gaussian noise. */
function gaussianTable(): Float32Array {
  if (gaussTable) return gaussTable;
  const t = new Float32Array(65536);
  for (let k = 0; k < t.length; k++) t[k] = inverseNormal((k + 0.5) / t.length);
  return (gaussTable = t);
}

/** Acklam's rational approximation of the inverse normal CDF (relative error < 1.2e-9). */
function inverseNormal(p: number): number {
  const a = [-39.69683028665376, 220.9460984245205, -275.9285104469687, 138.357751867269, -30.66479806614716, 2.506628277459239];
  const b = [-54.47609879822406, 161.5858368580409, -155.6989798598866, 66.80131188771972, -13.28068155288572];
  const c = [-0.007784894002430293, -0.3223964580411365, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
  const d = [0.007784695709041462, 0.3224671290700398, 2.445134137142996, 3.754408661907416];
  const pl = 0.02425;
  if (p < pl) {
    const q = Math.sqrt(-2 * Math.log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - pl) return -inverseNormal(1 - p);
  const q = p - 0.5,
    r = q * q;
  return (
    ((((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q) /
    (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1)
  );
}

/** Additive Gaussian read noise σ (grey levels) plus optional shot noise with variance shotNoise·value; deterministic given rng. */
export function addNoise(img: Float32Array, sigma: number, shotNoise: number, rng: Rng): void {
  const t = gaussianTable();
  for (let p = 0; p < img.length; p += 2) {
    const r = Math.floor(rng() * 4294967296);
    for (let h = 0; h < 2 && p + h < img.length; h++) {
      const v = img[p + h];
      const s = shotNoise > 0 ? Math.sqrt(sigma * sigma + shotNoise * Math.max(0, v)) : sigma;
      img[p + h] = v + s * t[h === 0 ? r & 0xffff : r >>> 16];
    }
  }
}

/** Rounds and clips to 0..255. */
export function quantize(img: Float32Array): Uint8Array {
  const out = new Uint8Array(img.length);
  for (let p = 0; p < img.length; p++) {
    const v = img[p];
    out[p] = v <= 0 ? 0 : v >= 255 ? 255 : (v + 0.5) | 0; // Uint8Array assignment truncates; +0.5 rounds half up like Math.round
  }
  return out;
}
