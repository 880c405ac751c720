// What a phone camera does to an image, as separate deterministic image operations on float planes:
// unsharp-mask sharpening, a Bayer colour filter mosaic and its bilinear demosaic, JPEG with 4:2:0 chroma, and the
// rolling-shutter exposure of a moving layer. renderPhoto (photo.ts) chains them; each is tested on its own.
import jpeg from 'jpeg-js';
import { gaussianBlur } from './degrade.ts';

/**
 * Unsharp mask, in place: out = in + amount·(in − G_σ(in)), G_σ the Gaussian of sigma `radiusPx` (radius ⌈3σ⌉).
 * On a step of height A that falls on a pixel boundary the first pixel on the bright side overshoots by
 * amount·A·Σ_{q≥1} k_q and the dark side undershoots as much (k the normalised discrete kernel): the halo.
 */
export function unsharpMask(img: Float32Array, w: number, h: number, radiusPx: number, amount: number): void {
  if (!(radiusPx > 0) || amount === 0) return;
  const blurred = img.slice();
  gaussianBlur(blurred, w, h, radiusPx);
  for (let p = 0; p < img.length; p++) img[p] += amount * (img[p] - blurred[p]);
}

/** Overshoot of unsharpMask on a pixel-aligned step of height 1, next to the step: amount·Σ_{q≥1} k_q. */
export function unsharpOvershoot(radiusPx: number, amount: number): number {
  const r = Math.max(1, Math.ceil(3 * radiusPx));
  let sum = 0,
    tail = 0;
  for (let q = -r; q <= r; q++) {
    const k = Math.exp(-(q * q) / (2 * radiusPx * radiusPx));
    sum += k;
    if (q >= 1) tail += k;
  }
  return (amount * tail) / sum;
}

/** Channel (0 R, 1 G, 2 B) of the RGGB colour filter over pixel (x, y): R at even row and column, B at odd ones. */
export const bayerChannel = (x: number, y: number): number => ((y & 1) === 0 ? ((x & 1) === 0 ? 0 : 1) : (x & 1) === 0 ? 1 : 2);

/** RGGB mosaic: each photosite keeps the one channel its filter passes. */
export function bayerMosaic(rgb: Float32Array[], w: number, h: number): Float32Array {
  const out = new Float32Array(w * h);
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) out[y * w + x] = rgb[bayerChannel(x, y)][y * w + x];
  return out;
}

/**
 * Bilinear demosaic of an RGGB mosaic (the textbook one, no edge awareness): a missing green is the mean of the four
 * green neighbours; a missing red or blue the mean of its two (same-row or same-column) or four (diagonal) nearest
 * sites. Borders reflect about the edge pixel, which keeps the filter parity.
 */
export function demosaicBilinear(m: Float32Array, w: number, h: number): Float32Array[] {
  if (w < 2 || h < 2) throw new Error(`demosaicBilinear: need at least 2x2 pixels, got ${w}x${h}`);
  const out = [new Float32Array(w * h), new Float32Array(w * h), new Float32Array(w * h)];
  for (let y = 0; y < h; y++) {
    const ru = (y === 0 ? 1 : y - 1) * w,
      rd = (y === h - 1 ? h - 2 : y + 1) * w,
      r0 = y * w;
    for (let x = 0; x < w; x++) {
      const xl = x === 0 ? 1 : x - 1,
        xr = x === w - 1 ? w - 2 : x + 1;
      const p = r0 + x,
        c = bayerChannel(x, y),
        v = m[p];
      const horiz = (m[r0 + xl] + m[r0 + xr]) / 2,
        vert = (m[ru + x] + m[rd + x]) / 2;
      if (c === 1) {
        out[1][p] = v;
        const redRow = (y & 1) === 0;
        out[0][p] = redRow ? horiz : vert;
        out[2][p] = redRow ? vert : horiz;
      } else {
        out[c][p] = v;
        out[1][p] = (horiz + vert) / 2;
        out[2 - c][p] = (m[ru + xl] + m[ru + xr] + m[rd + xl] + m[rd + xr]) / 4;
      }
    }
  }
  return out;
}

/** BT.601 luma of 8-bit RGB (what decodeJPEG and the detector's detectRGBA compute), rounded. */
export function lumaOfRGB(r: ArrayLike<number>, g: ArrayLike<number>, b: ArrayLike<number>): Uint8Array {
  const out = new Uint8Array(r.length);
  for (let p = 0; p < out.length; p++) {
    const y = 0.299 * r[p] + 0.587 * g[p] + 0.114 * b[p];
    out[p] = y <= 0 ? 0 : y >= 255 ? 255 : Math.round(y);
  }
  return out;
}

function encodeRGB(r: ArrayLike<number>, g: ArrayLike<number>, b: ArrayLike<number>, w: number, h: number, q: number): Uint8Array {
  const rgba = Buffer.alloc(w * h * 4);
  for (let p = 0; p < w * h; p++) {
    rgba[p * 4] = r[p];
    rgba[p * 4 + 1] = g[p];
    rgba[p * 4 + 2] = b[p];
    rgba[p * 4 + 3] = 255;
  }
  return jpeg.encode({ data: rgba, width: w, height: h }, q).data;
}

const decodeRGBA = (buf: Uint8Array): Uint8Array => jpeg.decode(buf, { useTArray: true, formatAsRGBA: true }).data as Uint8Array;

/**
 * JPEG round trip of an 8-bit RGB image with 4:2:0 chroma at `quality` (1..100), as a phone stores a photo, and the
 * RGB a decoder gives back. jpeg-js writes 4:4:4 only, so the two halves of a 4:2:0 file are coded apart with its
 * tables: the full-resolution luma Y (JFIF BT.601) as a grey JPEG (the luma table, exactly as in a 4:2:0 file), and the
 * chroma as a JPEG of the 2×2-averaged RGB image (its Cb, Cr at half resolution with the chroma table; the average of
 * in-gamut colours stays in gamut). The decoder side upsamples Cb, Cr bilinearly (libjpeg's "fancy" triangle filter),
 * converts to RGB and clips: chroma smeared across a colour edge changes the luma there only through that clipping.
 */
export function jpeg420RoundTrip(rgb: Uint8Array[], w: number, h: number, quality: number): Uint8Array[] {
  if (!(quality >= 1 && quality <= 100)) throw new Error(`jpeg420RoundTrip: quality must be in 1..100, got ${quality}`);
  const [R, G, B] = rgb;
  const n = w * h;
  const Y = new Uint8Array(n);
  for (let p = 0; p < n; p++) Y[p] = Math.round(0.299 * R[p] + 0.587 * G[p] + 0.114 * B[p]);
  const yDec = decodeRGBA(encodeRGB(Y, Y, Y, w, h, quality));
  const hw = Math.ceil(w / 2),
    hh = Math.ceil(h / 2);
  const hr = new Uint8Array(hw * hh),
    hg = new Uint8Array(hw * hh),
    hb = new Uint8Array(hw * hh);
  for (let j = 0; j < hh; j++)
    for (let i = 0; i < hw; i++) {
      let sr = 0,
        sg = 0,
        sb = 0,
        c = 0;
      for (let dy = 0; dy < 2; dy++)
        for (let dx = 0; dx < 2; dx++) {
          const x = 2 * i + dx,
            y = 2 * j + dy;
          if (x >= w || y >= h) continue;
          const p = y * w + x;
          sr += R[p];
          sg += G[p];
          sb += B[p];
          c++;
        }
      const q = j * hw + i;
      hr[q] = Math.round(sr / c);
      hg[q] = Math.round(sg / c);
      hb[q] = Math.round(sb / c);
    }
  const cDec = decodeRGBA(encodeRGB(hr, hg, hb, hw, hh, quality));
  const cb = new Float32Array(hw * hh),
    cr = new Float32Array(hw * hh);
  for (let q = 0; q < hw * hh; q++) {
    const r = cDec[q * 4],
      g = cDec[q * 4 + 1],
      b = cDec[q * 4 + 2];
    cb[q] = -0.168736 * r - 0.331264 * g + 0.5 * b;
    cr[q] = 0.5 * r - 0.418688 * g - 0.081312 * b;
  }
  const out = [new Uint8Array(n), new Uint8Array(n), new Uint8Array(n)];
  const clip = (v: number): number => (v <= 0 ? 0 : v >= 255 ? 255 : Math.round(v));
  for (let y = 0; y < h; y++) {
    const fy = Math.min(hh - 1, Math.max(0, (y - 0.5) / 2)),
      y0 = Math.floor(fy),
      y1 = Math.min(hh - 1, y0 + 1),
      ty = fy - y0;
    for (let x = 0; x < w; x++) {
      const fx = Math.min(hw - 1, Math.max(0, (x - 0.5) / 2)),
        x0 = Math.floor(fx),
        x1 = Math.min(hw - 1, x0 + 1),
        tx = fx - x0;
      const a = y0 * hw + x0,
        b = y0 * hw + x1,
        c = y1 * hw + x0,
        d = y1 * hw + x1;
      const w00 = (1 - tx) * (1 - ty),
        w10 = tx * (1 - ty),
        w01 = (1 - tx) * ty,
        w11 = tx * ty;
      const Cb = w00 * cb[a] + w10 * cb[b] + w01 * cb[c] + w11 * cb[d];
      const Cr = w00 * cr[a] + w10 * cr[b] + w01 * cr[c] + w11 * cr[d];
      const p = y * w + x,
        yy = yDec[p * 4];
      out[0][p] = clip(yy + 1.402 * Cr);
      out[1][p] = clip(yy - 0.344136 * Cb - 0.714136 * Cr);
      out[2][p] = clip(yy + 1.772 * Cb);
    }
  }
  return out;
}

/** Motion of a layer during the exposure: image velocity, exposure time and the rolling shutter's line time. */
export interface LayerMotion {
  /** Image velocity of the moving layer, px/s (u right, v down). */
  velocityPxPerS: [number, number];
  /** Exposure time of each row, ms (the motion blur is |v|·exposure px long). */
  exposureMs: number;
  /** Rolling shutter: time between the exposures of consecutive rows, µs (0 = global shutter). Rows are read top to bottom. */
  lineTimeUs?: number;
}

/** Time (s, 0 = the mid-frame row's exposure centre) at which a point at image row v0 (at time 0) is read. */
export function rollingShutterTime(m: LayerMotion, v0: number, height: number): number {
  const L = (m.lineTimeUs ?? 0) * 1e-6;
  return (L * (v0 - (height - 1) / 2)) / (1 - m.velocityPxPerS[1] * L);
}

/**
 * Composites a moving layer (premultiplied colour planes `prem` and coverage `alpha`, both rendered at time 0) over
 * the static planes `base`, in place. Row j is exposed during [t_j − E/2, t_j + E/2], t_j = (j − (H−1)/2)·lineTime;
 * within it the layer is sampled (bilinear, transparent outside) at 4 samples per px of travel: the result is
 * motion blur along the velocity and, with a line time, the rolling-shutter skew (a vertical edge leans by
 * vx·lineTime px per row).
 */
export function compositeMovingLayer(
  base: Float32Array[],
  prem: Float32Array[],
  alpha: Float32Array,
  w: number,
  h: number,
  m: LayerMotion,
): void {
  const [vx, vy] = m.velocityPxPerS;
  const E = m.exposureMs * 1e-3,
    L = (m.lineTimeUs ?? 0) * 1e-6;
  const travel = Math.hypot(vx, vy) * E;
  const n = travel > 1e-6 ? Math.ceil(travel * 4) + 1 : 1;
  let bx0 = w,
    by0 = h,
    bx1 = -1,
    by1 = -1;
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++)
      if (alpha[y * w + x] > 0) {
        if (x < bx0) bx0 = x;
        if (x > bx1) bx1 = x;
        if (y < by0) by0 = y;
        if (y > by1) by1 = y;
      }
  if (bx1 < 0) return;
  const nc = base.length;
  const acc = new Float64Array(nc);
  // Bilinear taps of one sample point, transparent outside the layer's bbox.
  const tapIdx = new Int32Array(4),
    tapW = new Float64Array(4);
  const taps = (sx: number, sy: number): void => {
    const x0 = Math.floor(sx),
      y0 = Math.floor(sy),
      tx = sx - x0,
      ty = sy - y0;
    let k = 0;
    for (let dy = 0; dy < 2; dy++)
      for (let dx = 0; dx < 2; dx++, k++) {
        const x = x0 + dx,
          y = y0 + dy;
        const wgt = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
        if (x < bx0 || x > bx1 || y < by0 || y > by1 || wgt === 0) {
          tapW[k] = 0;
          tapIdx[k] = 0;
        } else {
          tapW[k] = wgt;
          tapIdx[k] = y * w + x;
        }
      }
  };
  for (let j = 0; j < h; j++) {
    const tj = (j - (h - 1) / 2) * L;
    const ta = tj - E / 2,
      tb = tj + E / 2;
    const sy0 = j - vy * tb,
      sy1 = j - vy * ta;
    if (Math.max(sy0, sy1) < by0 - 1 || Math.min(sy0, sy1) > by1 + 1) continue;
    const xa = Math.max(0, Math.floor(bx0 + Math.min(vx * ta, vx * tb)) - 1),
      xb = Math.min(w - 1, Math.ceil(bx1 + Math.max(vx * ta, vx * tb)) + 1);
    for (let i = xa; i <= xb; i++) {
      let a = 0;
      acc.fill(0);
      for (let s = 0; s < n; s++) {
        const t = n === 1 ? tj : ta + ((tb - ta) * s) / (n - 1);
        taps(i - vx * t, j - vy * t);
        for (let k = 0; k < 4; k++) {
          const wk = tapW[k];
          if (wk === 0) continue;
          const q = tapIdx[k];
          a += wk * alpha[q];
          for (let c = 0; c < nc; c++) acc[c] += wk * prem[c][q];
        }
      }
      a /= n;
      const p = j * w + i;
      for (let c = 0; c < nc; c++) base[c][p] = base[c][p] * (1 - a) + acc[c] / n;
    }
  }
}
