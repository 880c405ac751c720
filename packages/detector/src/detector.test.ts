/// <reference types="node" />
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, it } from 'vitest';
import { createDetector, detectorWasmUrl, i420Bytes, type Detector, type Target } from './index.ts';
import {
  affine,
  affineEllipse,
  disc,
  holedSquare,
  letterO,
  median,
  mulberry32,
  quantile,
  rect,
  render,
  ring,
  stroke,
  type Shape,
} from './test-utils.ts';

const RATIO = 0.05 / 0.122;
let wasm: Buffer;
let det: Detector;

beforeAll(async () => {
  wasm = readFileSync(detectorWasmUrl);
  det = await createDetector(wasm, { track: false });
});

function nearest(targets: Target[], cx: number, cy: number): { t: Target | undefined; d: number } {
  let best: Target | undefined,
    bd = Infinity;
  for (const t of targets) {
    const d = Math.hypot(t.outer.cx - cx, t.outer.cy - cy);
    if (d < bd) {
      bd = d;
      best = t;
    }
  }
  return { t: best, d: bd };
}

/** Grid of rings with random sub-pixel centres, radius, tilt; returns shapes and truth. */
function ringField(w: number, h: number, n: number, seed: number, rMin: number, rMax: number, maxTiltRad: number) {
  const rnd = mulberry32(seed);
  const cols = Math.ceil(Math.sqrt((n * w) / h)),
    rows = Math.ceil(n / cols);
  const cw = w / cols,
    ch = h / rows;
  const shapes: Shape[] = [];
  const truth: { cx: number; cy: number; r: number }[] = [];
  for (let k = 0; k < n; k++) {
    const i = k % cols,
      j = Math.floor(k / cols);
    const r = Math.min(rMin + rnd() * (rMax - rMin), 0.33 * Math.min(cw, ch));
    const cx = (i + 0.5) * cw + (rnd() - 0.5) * (cw - 2.8 * r) * 0.5;
    const cy = (j + 0.5) * ch + (rnd() - 0.5) * (ch - 2.8 * r) * 0.5;
    shapes.push(ring(affine(cx, cy, r, rnd() * maxTiltRad, rnd() * Math.PI), RATIO, { paper: 1.3 }));
    truth.push({ cx, cy, r });
  }
  return { shapes, truth };
}

describe('ring detection', () => {
  it('is sub-pixel accurate on fronto-parallel rings (r >= 15 px, blur 1, noise 2)', () => {
    const W = 160,
      H = 160;
    const centreErr: number[] = [],
      axisErr: number[] = [],
      innerErr: number[] = [];
    for (const R of [15, 22, 34]) {
      for (let k = 0; k < 12; k++) {
        const cx = 80 + ((k * 0.137) % 1) - 0.5,
          cy = 80 + ((k * 0.311) % 1) - 0.5;
        const img = render(W, H, [ring(affine(cx, cy, R), RATIO, { paper: 1.3 })], {
          background: 120,
          blurSigma: 1,
          noiseSigma: 2,
          supersample: 8,
          seed: k + 7,
        });
        const r = det.detect(img, W, H);
        expect(r.targets.length).toBe(1);
        const o = r.targets[0].outer,
          i = r.targets[0].inner;
        centreErr.push(Math.hypot(o.cx - cx, o.cy - cy));
        axisErr.push(Math.abs(o.a - R) / R, Math.abs(o.b - R) / R);
        innerErr.push(Math.abs((i.a + i.b) / 2 - RATIO * R) / (RATIO * R));
      }
    }
    expect(median(centreErr)).toBeLessThan(0.02);
    expect(quantile(centreErr, 0.95)).toBeLessThan(0.05);
    expect(median(axisErr)).toBeLessThan(0.001);
    expect(median(innerErr)).toBeLessThan(0.004);
  });

  it('fits tilted rings (affine, up to 60 deg) with the right axes and angle', () => {
    const W = 200,
      H = 200;
    for (const [tilt, axis] of [
      [0.7, 0.3],
      [1.0, -1.1],
      [Math.PI / 3, 1.4],
    ]) {
      const A = affine(100.3, 99.6, 40, tilt, axis);
      const truth = affineEllipse(A);
      const img = render(W, H, [ring(A, RATIO, { paper: 1.3 })], { background: 110, blurSigma: 0.8, noiseSigma: 2, supersample: 6 });
      const r = det.detect(img, W, H);
      expect(r.targets.length).toBe(1);
      const o = r.targets[0].outer;
      expect(Math.hypot(o.cx - truth.cx, o.cy - truth.cy)).toBeLessThan(0.05);
      expect(Math.abs(o.a - truth.a) / truth.a).toBeLessThan(0.003);
      expect(Math.abs(o.b - truth.b) / truth.b).toBeLessThan(0.004);
      let da = Math.abs(o.angle - truth.angle) % Math.PI;
      da = Math.min(da, Math.PI - da);
      expect(da).toBeLessThan(0.01);
      expect(r.targets[0].score).toBeGreaterThan(0.5);
    }
  });

  it('finds every ring in one scan with no target count (40 rings, 1280x720)', () => {
    const W = 1280,
      H = 720;
    const { shapes, truth } = ringField(W, H, 40, 3, 12, 40, 1.0);
    const img = render(W, H, shapes, { background: 100, blurSigma: 0.8, noiseSigma: 2, supersample: 3 });
    const r = det.detect(img, W, H);
    expect(r.stats.fullScan).toBe(true);
    expect(r.targets.length).toBe(40);
    for (const t of truth) expect(nearest(r.targets, t.cx, t.cy).d).toBeLessThan(0.1);
  });

  it('honours maxTargets', async () => {
    const d = await createDetector(wasm, { track: false, maxTargets: 5 });
    const W = 640,
      H = 360;
    const { shapes } = ringField(W, H, 12, 5, 12, 25, 0.5);
    const r = d.detect(render(W, H, shapes, { background: 100, supersample: 2 }), W, H);
    expect(r.targets.length).toBe(5);
  });

  it('rejects wrong-ratio rings, discs, holed squares, letters and strokes', () => {
    const W = 640,
      H = 480;
    const shapes: Shape[] = [
      ring(affine(60, 60, 30), 0.3, { paper: 1.3 }),
      ring(affine(160, 60, 30), 0.6, { paper: 1.3 }),
      ring(affine(260, 60, 30, 0.8, 0.4), 0.3, { paper: 1.3 }),
      ring(affine(360, 60, 30, 0.8, 0.4), 0.6, { paper: 1.3 }),
      disc(affine(460, 60, 30)),
      disc(affine(560, 60, 25, 0.9, 1)),
      holedSquare(affine(60, 180, 30), RATIO, true),
      holedSquare(affine(160, 180, 30), RATIO, false),
      holedSquare(affine(260, 180, 30, 0.5, 0.3), 0.5, true),
      holedSquare(affine(360, 180, 20), 0.35, true),
      letterO(460, 180, 22, 30, 5),
      letterO(560, 180, 25, 25, 7),
      letterO(60, 300, 12, 16, 3),
      stroke(140, 260, 220, 340, 5),
      stroke(260, 280, 330, 280, 6),
      rect(380, 260, 460, 340, 40),
      letterO(560, 300, 30, 30, 9),
      letterO(60, 420, 20, 20, 6),
    ];
    const bg = render(W, H, [rect(0, 0, W, H, 225), ...shapes], { background: 225, blurSigma: 0.8, noiseSigma: 2, supersample: 3 });
    const r = det.detect(bg, W, H);
    expect(r.targets).toEqual([]);
    // the right ratio at the same sizes is found
    const ok = render(W, H, [rect(0, 0, W, H, 225), ring(affine(60, 60, 30), RATIO), ring(affine(260, 60, 30, 0.8, 0.4), RATIO)], {
      background: 225,
      blurSigma: 0.8,
      noiseSigma: 2,
    });
    expect(det.detect(ok, W, H).targets.length).toBe(2);
  });

  it('rejects a half-occluded ring rather than reporting a wrong ellipse', () => {
    const W = 200,
      H = 200;
    const img = render(W, H, [ring(affine(100, 100, 40), RATIO, { paper: 1.3 }), rect(100, 40, 170, 170, 70)], {
      background: 120,
      blurSigma: 0.8,
      noiseSigma: 2,
    });
    const r = det.detect(img, W, H);
    for (const t of r.targets) expect(Math.abs(t.outer.a - 40)).toBeLessThan(0.5);
  });

  it('keeps recall under a strong light gradient, low contrast and under-exposure', () => {
    const W = 960,
      H = 540;
    const cases = [
      { light: (x: number) => 0.25 + 0.75 * (x / W) },
      { contrast: 0.3 },
      { light: () => 0.25 },
      { light: (x: number, y: number) => 0.35 + 0.65 * Math.abs(Math.sin((x + y) / 300)), contrast: 0.7 },
    ];
    let found = 0,
      total = 0;
    cases.forEach((c, ci) => {
      const { shapes, truth } = ringField(W, H, 24, 11 + ci, 12, 35, 0.9);
      const img = render(W, H, [rect(0, 0, W, H, 150), ...shapes], {
        background: 150,
        blurSigma: 1,
        noiseSigma: 2,
        supersample: 2,
        seed: ci,
        ...c,
      });
      const r = det.detect(img, W, H);
      for (const t of truth) {
        total++;
        if (nearest(r.targets, t.cx, t.cy).d < 0.5) found++;
      }
      expect(r.targets.length).toBeLessThanOrEqual(truth.length);
    });
    expect(found / total).toBeGreaterThanOrEqual(0.95);
  });
});

describe('blurred round letters', () => {
  // The falses left on marker-free cluttered frames were blurred letter "o"s of 5-10 px radius: a thin stroke blurred
  // until its thresholded ring has a marker's proportions, but only 20-25 grey levels darker than its hole.
  const shot = (r: number, blur: number, ink: number, white: number) => {
    const img = render(160, 120, [ring(affine(80.3, 60.6, r), RATIO, { ink, white, paper: 1.4 })], {
      background: white,
      blurSigma: blur,
      noiseSigma: 1,
      seed: 3,
    });
    return det.detect(img, 160, 120);
  };

  it('rejects a small ring blurred by more than 0.12 of its radius that is less than 1.5 × minContrast darker than its disc (code 26)', () => {
    const faint = shot(7, 1, 95, 145);
    expect(faint.targets).toEqual([]);
    expect(faint.stats.rejections[26]).toBe(1);
  });

  it("rejects it when blurred by more than 0.14 of its radius and less than 0.4 of the disc's brightness darker (code 26)", () => {
    // the price: a faint print (ink 85 on paper 145) this small and this blurred is taken for a letter too
    const faintPrint = shot(7, 1, 85, 145);
    expect(faintPrint.targets).toEqual([]);
    expect(faintPrint.stats.rejections[26]).toBe(1);
  });

  it('still finds such a ring printed with ordinary contrast, a less blurred faint one, and a large ring just as faint', () => {
    expect(shot(7, 1, 40, 160).targets).toHaveLength(1);
    expect(shot(8, 1.2, 40, 150).targets).toHaveLength(1);
    expect(shot(9, 0.8, 85, 145).targets).toHaveLength(1);
    const large = shot(20, 1.4, 110, 140);
    expect(large.targets).toHaveLength(1);
    expect(large.targets[0].discBrightness - large.targets[0].ringBrightness).toBeLessThan(30);
  });
});

describe('tracking', () => {
  it('tracks in windows, then re-acquires a jumped target in the same frame', async () => {
    const d = await createDetector(wasm, { fullScanEvery: 100 });
    const W = 640,
      H = 480;
    const frame = (x: number, y: number) =>
      render(W, H, [ring(affine(x, y, 20), RATIO, { paper: 1.3 }), ring(affine(500, 380, 25), RATIO, { paper: 1.3 })], {
        background: 120,
        blurSigma: 0.8,
        noiseSigma: 2,
        supersample: 2,
      });
    const r1 = d.detect(frame(100, 100), W, H);
    expect(r1.stats.fullScan).toBe(true);
    expect(r1.targets.length).toBe(2);
    const r2 = d.detect(frame(104, 103), W, H);
    expect(r2.stats.fullScan).toBe(false);
    expect(r2.stats.tracked).toBe(2);
    expect(r2.stats.trackedFound).toBe(2);
    expect(nearest(r2.targets, 104, 103).d).toBeLessThan(0.05);
    expect(r2.stats.pixelsVisited).toBeLessThan(r1.stats.pixelsVisited / 4);
    const r3 = d.detect(frame(400, 150), W, H); // jump
    expect(r3.stats.fullScan).toBe(true);
    expect(r3.targets.length).toBe(2);
    expect(nearest(r3.targets, 400, 150).d).toBeLessThan(0.05);
    d.reset();
    expect(d.detect(frame(400, 150), W, H).stats.fullScan).toBe(true);
  });

  it('follows a marker moving 7 px per frame on the fill-free fast path (constant-velocity prediction)', async () => {
    const d = await createDetector(wasm, { fullScanEvery: 100 });
    const W = 640,
      H = 480;
    const frame = (x: number) =>
      render(W, H, [ring(affine(x, 240, 20), RATIO, { paper: 1.3 })], { background: 120, blurSigma: 0.8, noiseSigma: 2, supersample: 2 });
    const visited: number[] = [];
    for (let f = 0; f < 8; f++) {
      const x = 150 + 7 * f;
      const r = d.detect(frame(x), W, H);
      expect(r.targets.length, `frame ${f}`).toBe(1);
      expect(nearest(r.targets, x, 240).d, `frame ${f}`).toBeLessThan(0.05);
      visited.push(r.stats.pixelsVisited);
    }
    // from the third frame on the motion is known: no flood fill at all, only the refinement rays
    expect(Math.max(...visited.slice(2))).toBe(0);
  });

  it('runs a full scan every fullScanEvery frames to pick up new markers', async () => {
    const d = await createDetector(wasm, { fullScanEvery: 3 });
    const W = 320,
      H = 240;
    const one = render(W, H, [ring(affine(80, 80, 20), RATIO)], { background: 120, supersample: 2 });
    const two = render(W, H, [ring(affine(80, 80, 20), RATIO), ring(affine(230, 150, 20), RATIO)], { background: 120, supersample: 2 });
    const full = [d.detect(one, W, H), d.detect(two, W, H), d.detect(two, W, H), d.detect(two, W, H)].map((r) => [
      r.stats.fullScan,
      r.targets.length,
    ]);
    expect(full).toEqual([
      [true, 1],
      [false, 1],
      [false, 1],
      [true, 2],
    ]);
  });
});

describe('frame input', () => {
  const W = 203,
    H = 151;
  const img = render(W, H, [ring(affine(90.4, 70.2, 25), RATIO)], { background: 120, blurSigma: 0.8, noiseSigma: 2 });

  it('handles stride and gives the same result as packed rows', () => {
    const stride = 256;
    const padded = new Uint8Array(stride * H).fill(7);
    for (let y = 0; y < H; y++) padded.set(img.subarray(y * W, (y + 1) * W), y * stride);
    const a = det.detect(img, W, H).targets,
      b = det.detect(padded, W, H, stride).targets;
    expect(a.length).toBe(1);
    expect(b).toEqual(a);
  });

  it('RGBA path (BT.601 in wasm) matches the luma path on grey input', () => {
    const rgba = new Uint8ClampedArray(W * H * 4);
    for (let i = 0; i < W * H; i++) {
      rgba[4 * i] = rgba[4 * i + 1] = rgba[4 * i + 2] = img[i];
      rgba[4 * i + 3] = 255;
    }
    const grey = new Uint8Array(W * H);
    for (let i = 0; i < W * H; i++) grey[i] = (256 * img[i]) >> 8;
    expect(det.detectRGBA(rgba, W, H).targets).toEqual(det.detect(grey, W, H).targets);
    const wide = new Uint8Array((W * 4 + 12) * H);
    for (let y = 0; y < H; y++) wide.set(rgba.subarray(y * W * 4, (y + 1) * W * 4), y * (W * 4 + 12));
    expect(det.detectRGBA(wide, W, H, W * 4 + 12).targets).toEqual(det.detect(grey, W, H).targets);
  });

  it('rejects bad input with an Error naming the argument', () => {
    expect(() => det.detect(img, 0, H)).toThrow(/width/);
    expect(() => det.detect(img, -5, H)).toThrow(/width/);
    expect(() => det.detect(img, W, 1.5)).toThrow(/height/);
    expect(() => det.detect(img, W, NaN)).toThrow(/height/);
    expect(() => det.detect(img.subarray(0, 100), W, H)).toThrow(/luma.*too short/);
    expect(() => det.detect(img, W, H, W - 1)).toThrow(/stride/);
    expect(() => det.detect(new Uint8Array(10), 9000, 9000)).toThrow(/exceeds/);
    expect(() => det.detect([] as unknown as Uint8Array, W, H)).toThrow(/luma must be a Uint8Array/);
    expect(() => det.detectRGBA(new Uint8Array(W * H * 3), W, H)).toThrow(/rgba.*too short/);
    expect(() => det.detectRGBA(new Uint8Array(W * H * 4), W, H, 17)).toThrow(/strideBytes/);
    // the detector still works after the errors
    expect(det.detect(img, W, H).targets.length).toBe(1);
  });

  it('frameBuffer has room for a whole I420 frame, luma first; detect() reads the luma and leaves the chroma', async () => {
    const d = await createDetector(wasm, { track: false });
    for (const [w, h] of [
      [W, H],
      [641, 481],
      [3, 3],
    ] as const) {
      const plane = d.frameBuffer(w, h);
      const need = w * h + 2 * Math.ceil(w / 2) * Math.ceil(h / 2);
      expect(i420Bytes(w, h)).toBe(need);
      expect(plane.length).toBeGreaterThanOrEqual(need);
    }
    const plane = d.frameBuffer(W, H);
    const n = W * H;
    plane.set(img.subarray(0, n));
    // chroma as VideoFrame.copyTo would write it: U then V, ceil(w/2) x ceil(h/2) each
    for (let i = n; i < plane.length; i++) plane[i] = (i * 7) & 255;
    const chroma = plane.slice(n);
    const inPlace = d.detect(plane, W, H);
    const copied = (await createDetector(wasm, { track: false })).detect(img, W, H);
    expect(inPlace.targets.map((t) => t.outer)).toEqual(copied.targets.map((t) => t.outer));
    expect(inPlace.targets.length).toBe(1);
    expect(plane.slice(n)).toEqual(chroma);
    expect(plane.subarray(0, n)).toEqual(img.subarray(0, n));
    // the luma view of the plane works too (stride = width)
    expect(d.detect(plane.subarray(0, n), W, H).targets.map((t) => t.outer)).toEqual(copied.targets.map((t) => t.outer));
  });

  it('does not grow memory across frames of the same size', () => {
    det.detect(img, W, H);
    const before = det.memoryBytes;
    for (let k = 0; k < 20; k++) det.detect(img, W, H);
    det.findBlobs(img, W, H);
    expect(det.memoryBytes).toBe(before);
  });
});

describe('options', () => {
  it('validates and applies options without re-creating', async () => {
    const d = await createDetector(wasm, { track: false });
    expect(() => d.setOptions({ edgeRays: 4 })).toThrow(/edgeRays.*\[8, 256\]/);
    expect(() => d.setOptions({ fullScanEvery: 0.5 })).toThrow(/fullScanEvery/);
    expect(() => d.setOptions({ innerDiameterM: 0.2 })).toThrow(/innerDiameterM.*smaller than outerDiameterM/);
    expect(() => d.setOptions({ nope: 1 } as never)).toThrow(/unknown detector option "nope"/);
    await expect(createDetector(wasm, { minContrast: -1 })).rejects.toThrow(/minContrast/);
    await expect(createDetector(new Uint8Array([1, 2, 3]))).rejects.toThrow();
    const W = 200,
      H = 200;
    const img = render(W, H, [ring(affine(100, 100, 40), 0.6, { paper: 1.3 })], { background: 120, supersample: 2 });
    expect(d.detect(img, W, H).targets.length).toBe(0);
    d.setOptions({ innerDiameterM: 0.6 * 0.122 });
    expect(d.options.innerDiameterM).toBeCloseTo(0.0732);
    expect(d.detect(img, W, H).targets.length).toBe(1);
  });

  it('returns debug buffers when asked', async () => {
    const d = await createDetector(wasm, { debug: true });
    const W = 100,
      H = 90;
    const r = d.detect(render(W, H, [ring(affine(50, 45, 20), RATIO)], { background: 120 }), W, H);
    expect(r.debug).toBeDefined();
    expect(r.debug!.blocksWide).toBe(7);
    expect(r.debug!.thresholdMap.length).toBe(7 * 6);
    expect(r.debug!.labelled.length).toBe(W * H);
    expect(r.debug!.labelled[45 * W + 50]).toBe(1);
  });
});

describe('findBlobs', () => {
  it('finds the dots of an asymmetric circles grid with sub-pixel centres', () => {
    const W = 640,
      H = 480;
    const shapes: Shape[] = [rect(40, 40, 600, 440, 225)];
    const truth: [number, number][] = [];
    const s = 30,
      rDot = 9;
    for (let i = 0; i < 4; i++)
      for (let j = 0; j < 11; j++) {
        const x = 80 + (2 * j + (i % 2)) * s * 0.75 + 0.37 * i,
          y = 120 + i * s * 1.5 + 0.21 * j;
        truth.push([x, y]);
        shapes.push(disc(affine(x, y, rDot, 0.3, 0.2), 25));
      }
    const img = render(W, H, shapes, { background: 90, blurSigma: 1, noiseSigma: 2, supersample: 4, light: (x) => 0.6 + 0.4 * (x / W) });
    const blobs = det.findBlobs(img, W, H, W, { minPixels: 50, maxPixels: 2000 });
    const errs: number[] = [];
    for (const [x, y] of truth) {
      let bd = Infinity;
      for (const b of blobs) bd = Math.min(bd, Math.hypot(b.cx - x, b.cy - y));
      errs.push(bd);
    }
    expect(blobs.length).toBe(44);
    expect(Math.max(...errs)).toBeLessThan(0.08);
    expect(median(errs)).toBeLessThan(0.03);
    expect(blobs.every((b) => b.refined && b.mean < 120 && b.pixels > 150)).toBe(true);
    const glob = det.findBlobs(img, W, H, W, { minPixels: 50, maxPixels: 2000, threshold: 100 });
    expect(glob.length).toBe(44);
    const bright = det.findBlobs(
      img.map((v) => 255 - v),
      W,
      H,
      W,
      { dark: false, minPixels: 50, maxPixels: 2000 },
    );
    expect(bright.length).toBe(44);
    expect(() => det.findBlobs(img, W, H, W, { threshold: 300 })).toThrow(/threshold/);
    expect(() => det.findBlobs(img, W, H, W, { minPixels: 10, maxPixels: 5 })).toThrow(/maxPixels/);
  });
});
