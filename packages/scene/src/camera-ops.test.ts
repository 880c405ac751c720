// The camera's image operations, each checked by its physical effect.
import { describe, expect, test } from 'vitest';
import { makeCamera } from './camera.ts';
import {
  bayerChannel,
  bayerMosaic,
  demosaicBilinear,
  jpeg420RoundTrip,
  lumaOfRGB,
  rollingShutterTime,
  unsharpMask,
  unsharpOvershoot,
} from './camera-ops.ts';
import { jpegRoundTrip } from './io.ts';
import { renderPhoto } from './photo.ts';
import type { ScenePlanar } from './types.ts';

const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];

describe('sharpening halo', () => {
  test.each([
    [1, 0.5],
    [1.5, 1],
    [2, 1.5],
  ])('unsharp mask radius %s px, amount %s: the halo next to a pixel-aligned step overshoots by amount·A·Σ_{q≥1}k_q', (radius, amount) => {
    const w = 64,
      h = 8,
      A = 100,
      lo = 60;
    const img = new Float32Array(w * h);
    for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) img[y * w + x] = x >= 32 ? lo + A : lo;
    unsharpMask(img, w, h, radius, amount);
    const over = unsharpOvershoot(radius, amount) * A;
    expect(over).toBeGreaterThan(0.1 * amount * A);
    expect(img[3 * w + 32] - (lo + A)).toBeCloseTo(over, 3); // bright side, first pixel
    expect(lo - img[3 * w + 31]).toBeCloseTo(over, 3); // dark side, mirror image
    expect(img[3 * w + 60]).toBeCloseTo(lo + A, 3); // far from the edge: unchanged
    expect(Math.max(...img.subarray(3 * w, 4 * w))).toBeCloseTo(lo + A + over, 3); // the peak is that pixel
  });
});

describe('Bayer mosaic and bilinear demosaic', () => {
  test('RGGB layout; a flat colour comes back exactly; a grey step gets the textbook zipper only at the edge', () => {
    expect([bayerChannel(0, 0), bayerChannel(1, 0), bayerChannel(0, 1), bayerChannel(1, 1)]).toEqual([0, 1, 1, 2]);
    const w = 16,
      h = 12,
      n = w * h;
    const flat = [new Float32Array(n).fill(200), new Float32Array(n).fill(90), new Float32Array(n).fill(30)];
    const back = demosaicBilinear(bayerMosaic(flat, w, h), w, h);
    for (let c = 0; c < 3; c++) for (let p = 0; p < n; p++) expect(back[c][p]).toBe(flat[c][p]);
    // A vertical grey step at x = 7.5: every channel must be exact two pixels away; at the edge the error is bounded by the step.
    const step = new Float32Array(n);
    for (let p = 0; p < n; p++) step[p] = p % w >= 8 ? 200 : 40;
    const rec = demosaicBilinear(bayerMosaic([step, step, step], w, h), w, h);
    for (let y = 0; y < h; y++)
      for (let x = 0; x < w; x++) {
        const p = y * w + x;
        for (let c = 0; c < 3; c++) {
          if (x <= 5 || x >= 10) expect(rec[c][p]).toBe(step[p]);
          else expect(Math.abs(rec[c][p] - step[p])).toBeLessThanOrEqual(160);
        }
      }
  });
});

describe('JPEG with 4:2:0 chroma', () => {
  test('a grey image gives exactly the grey JPEG luma (chroma is flat)', () => {
    const w = 48,
      h = 32,
      g = new Uint8Array(w * h);
    for (let p = 0; p < g.length; p++) g[p] = (p * 37) % 251;
    const out = jpeg420RoundTrip([g, g, g], w, h, 70);
    const luma = lumaOfRGB(out[0], out[1], out[2]);
    expect(Buffer.compare(Buffer.from(luma), Buffer.from(jpegRoundTrip(g, w, h, 70)))).toBe(0);
  });
  test('chroma at half resolution: a 1-px red column on blue of equal luma bleeds its red into both neighbours; luma stays within a few levels', () => {
    const w = 32,
      h = 32,
      n = w * h;
    const R = new Uint8Array(n),
      G = new Uint8Array(n),
      B = new Uint8Array(n);
    // a reddish column (180, 80, 80) on a cyan-blue (60, 110, 240) of the same luma
    const yRed = 0.299 * 180 + 0.587 * 80 + 0.114 * 80;
    for (let p = 0; p < n; p++) {
      const red = p % w === 15;
      R[p] = red ? 180 : 60;
      G[p] = red ? 80 : 110;
      B[p] = red ? 80 : 240;
    }
    const out = jpeg420RoundTrip([R, G, B], w, h, 95);
    const row = 16 * w;
    expect(out[0][row + 15]).toBeLessThan(150); // the red column lost much of its red to its 2×2 chroma block
    expect(out[0][row + 14] + out[0][row + 16]).toBeGreaterThan(2 * 60 + 40); // and its neighbours gained it
    const l = lumaOfRGB(out[0], out[1], out[2]);
    for (let x = 10; x < 20; x++) expect(Math.abs(l[row + x] - Math.round(yRed))).toBeLessThanOrEqual(8);
  });
});

describe('rolling shutter and motion blur of a moving layer', () => {
  const cam = makeCamera(200, 200, { fx: 400, fy: 400 });
  // A bright fronto-parallel square (80 px side) on a dark background, moving right.
  const square: ScenePlanar = { kind: 'paper', position: [0, 0, 1], R: I, widthM: 0.2, heightM: 0.2, grey: 220 };
  /** Left edge of the square on row y from the light it lets through (exact under resampling): 100.5 − Σ_{x<=100}(v − 40)/180. */
  const edgeByArea = (luma: Uint8Array, y: number): number => {
    let s = 0;
    for (let x = 20; x <= 100; x++) s += (luma[y * 200 + x] - 40) / 180;
    return 100.5 - s;
  };
  /** 50 %-crossing of the square's left edge on row y (the first rising crossing). */
  const leftEdge = (luma: Uint8Array, y: number): number => {
    for (let x = 1; x < 200; x++) {
      const a = luma[y * 200 + x - 1],
        b = luma[y * 200 + x];
      if (a < 130 && b >= 130) return x - 1 + (130 - a) / (b - a);
    }
    return NaN;
  };
  test('a vertical edge leans by speed × line time per row (1000 px/s × 20 µs = 0.02 px/row)', () => {
    const f = renderPhoto({
      camera: cam,
      objects: [square],
      background: 40,
      supersample: 4,
      motion: { objects: [0], velocityPxPerS: [1000, 0], exposureMs: 0, lineTimeUs: 20 },
    });
    const ys: number[] = [],
      xs: number[] = [];
    for (let y = 70; y <= 130; y++) {
      ys.push(y);
      xs.push(edgeByArea(f.luma, y));
    }
    const my = ys.reduce((a, b) => a + b) / ys.length,
      mx = xs.reduce((a, b) => a + b) / xs.length;
    let sxy = 0,
      syy = 0;
    ys.forEach((y, k) => {
      sxy += (y - my) * (xs[k] - mx);
      syy += (y - my) ** 2;
    });
    expect(sxy / syy).toBeCloseTo(0.02, 3);
    // the row through the centre is read at time 0 there, so the centre's truth is where the square was
    expect(mx).toBeCloseTo(99.5 - 40 + 0.02 * (my - 99.5), 1);
    expect(rollingShutterTime({ velocityPxPerS: [1000, 0], exposureMs: 0, lineTimeUs: 20 }, 149.5, 200)).toBeCloseTo(50 * 20e-6, 12);
  });
  test('motion blur: the edge ramp is speed × exposure long (1000 px/s × 8 ms = 8 px), centred on the still edge', () => {
    const f = renderPhoto({
      camera: cam,
      objects: [square],
      background: 40,
      supersample: 4,
      motion: { objects: [0], velocityPxPerS: [1000, 0], exposureMs: 8 },
    });
    const row = 100 * 200;
    let x10 = NaN,
      x90 = NaN;
    for (let x = 1; x < 100; x++) {
      const a = f.luma[row + x - 1],
        b = f.luma[row + x];
      if (Number.isNaN(x10) && a < 58 && b >= 58) x10 = x - 1 + (58 - a) / (b - a);
      if (Number.isNaN(x90) && a < 202 && b >= 202) x90 = x - 1 + (202 - a) / (b - a);
    }
    expect(x90 - x10).toBeCloseTo(0.8 * 8, 0); // a box ramp: 10 %..90 % spans 0.8 of its length
    expect(leftEdge(f.luma, 100)).toBeCloseTo(59.5, 1);
  });
  test.each([
    [[1300, 750], 0, 25],
    [[1300, 750], 6, 25],
    [[-2000, 300], 4, 30],
  ] as const)('truth of a moving ring (v %j px/s, %s ms, %s µs/line) is its darkness centroid within 0.01 px', (v, e, L) => {
    const c400 = makeCamera(400, 400, { fx: 500, fy: 500 });
    const f = renderPhoto({
      camera: c400,
      objects: [{ kind: 'roundel', position: [0.03, 0.05, 0.6], R: I, paperM: 0.25 }],
      background: 230,
      supersample: 4,
      motion: { objects: [0], velocityPxPerS: [v[0], v[1]], exposureMs: e, lineTimeUs: L },
    });
    let sum = 0,
      sx = 0,
      sy = 0;
    for (let y = 0; y < 400; y++)
      for (let x = 0; x < 400; x++) {
        const d = 230 - f.luma[y * 400 + x];
        sum += d;
        sx += d * x;
        sy += d * y;
      }
    const t = f.truth[0].centrePx;
    expect(Math.hypot(sx / sum - t[0], sy / sum - t[1])).toBeLessThan(0.01);
    expect(Math.hypot(t[0] - 224.5, t[1] - 241.167)).toBeGreaterThan(0.5); // the skew moved it
  });
});
