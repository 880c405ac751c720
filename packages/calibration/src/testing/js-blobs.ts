import type { Blob, BlobFinder } from '../types.ts';

/**
 * Test-only dark-blob labeller (Otsu threshold, 4-connected flood fill, moment ellipse) with the detector's
 * `findBlobs` signature; used when the wasm detector is not built.
 */
export const jsBlobFinder: BlobFinder = {
  findBlobs(luma, width, height, stride = width, opts = {}) {
    const minPixels = opts.minPixels ?? 8,
      maxPixels = opts.maxPixels ?? width * height;
    const hist = new Array<number>(256).fill(0);
    for (let y = 0; y < height; y++) for (let x = 0; x < width; x++) hist[luma[y * stride + x]]++;
    const thr = typeof opts.threshold === 'number' ? opts.threshold : otsu(hist, width * height);
    const seen = new Uint8Array(width * height);
    const stack = new Int32Array(width * height);
    const out: Blob[] = [];
    for (let y0 = 0; y0 < height; y0++)
      for (let x0 = 0; x0 < width; x0++) {
        const i0 = y0 * width + x0;
        if (seen[i0] || luma[y0 * stride + x0] >= thr) continue;
        let sp = 0;
        stack[sp++] = i0;
        seen[i0] = 1;
        let n = 0,
          sx = 0,
          sy = 0,
          sxx = 0,
          syy = 0,
          sxy = 0,
          sum = 0,
          bx0 = x0,
          bx1 = x0,
          by0 = y0,
          by1 = y0;
        while (sp) {
          const i = stack[--sp],
            x = i % width,
            y = (i - x) / width;
          n++;
          sx += x;
          sy += y;
          sxx += x * x;
          syy += y * y;
          sxy += x * y;
          sum += luma[y * stride + x];
          if (x < bx0) bx0 = x;
          if (x > bx1) bx1 = x;
          if (y < by0) by0 = y;
          if (y > by1) by1 = y;
          const nb = [x > 0 ? i - 1 : -1, x < width - 1 ? i + 1 : -1, y > 0 ? i - width : -1, y < height - 1 ? i + width : -1];
          for (const j of nb) {
            if (j < 0 || seen[j]) continue;
            const jx = j % width,
              jy = (j - jx) / width;
            if (luma[jy * stride + jx] >= thr) continue;
            seen[j] = 1;
            stack[sp++] = j;
          }
        }
        if (n < minPixels || n > maxPixels) continue;
        const cx = sx / n,
          cy = sy / n;
        const mxx = sxx / n - cx * cx + 1 / 12,
          myy = syy / n - cy * cy + 1 / 12,
          mxy = sxy / n - cx * cy;
        const tr = (mxx + myy) / 2,
          det = Math.sqrt(((mxx - myy) / 2) ** 2 + mxy * mxy);
        const l1 = tr + det,
          l2 = Math.max(tr - det, 1e-9);
        out.push({
          cx,
          cy,
          pixels: n,
          a: 2 * Math.sqrt(l1),
          b: 2 * Math.sqrt(l2),
          angle: 0.5 * Math.atan2(2 * mxy, mxx - myy),
          mean: sum / n,
          bbox: { x0: bx0, y0: by0, x1: bx1, y1: by1 },
        });
      }
    return out;
  },
};

function otsu(hist: number[], total: number): number {
  let sum = 0;
  for (let i = 0; i < 256; i++) sum += i * hist[i];
  let sumB = 0,
    wB = 0,
    best = 0,
    thr = 128;
  for (let t = 0; t < 256; t++) {
    wB += hist[t];
    if (!wB) continue;
    const wF = total - wB;
    if (!wF) break;
    sumB += t * hist[t];
    const mB = sumB / wB,
      mF = (sum - sumB) / wF;
    const between = wB * wF * (mB - mF) ** 2;
    if (between > best) {
      best = between;
      thr = t + 1;
    }
  }
  return thr;
}
