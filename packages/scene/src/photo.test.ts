// renderPhoto's stages checked by their physical effect, measured on the rendered frame.
import { describe, expect, test } from 'vitest';
import { makeCamera } from './camera.ts';
import { renderScene } from './render.ts';
import { renderPhoto, type PhotoOptions } from './photo.ts';
import { cutOut, greyPrint, inkSpread, onRobotBody, touchingClutter, withGuideCircle } from './print.ts';
import { blurredEdgeShiftPx, inverseTone, linearToSrgb, srgbToLinear, toneFunction } from './tone.ts';
import type { ScenePlanar } from './types.ts';

const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
const cam = makeCamera(400, 400, { fx: 500, fy: 500 });
const C = (cam.width - 1) / 2;
/** A fronto-parallel roundel at the image centre of outer radius radiusPx. */
const roundel = (radiusPx: number, extra: Partial<ScenePlanar> = {}): ScenePlanar => ({
  kind: 'roundel',
  position: [0, 0, (500 * 0.061) / radiusPx],
  R: I,
  ...extra,
});

/** Bilinear sample of a luma plane. */
function at(luma: Uint8Array, w: number, x: number, y: number): number {
  const x0 = Math.floor(x),
    y0 = Math.floor(y),
    tx = x - x0,
    ty = y - y0,
    p = y0 * w + x0;
  return (1 - ty) * ((1 - tx) * luma[p] + tx * luma[p + 1]) + ty * ((1 - tx) * luma[p + w] + tx * luma[p + w + 1]);
}

/**
 * Mean radius (over 90 rays from the centre) where the radial profile crosses the mid-level between the plateau
 * levels inside [r0, r1]: the first crossing from `from` toward `to` plateau. Used for the apparent ring radii.
 */
function edgeRadius(luma: Uint8Array, w: number, r0: number, r1: number, lvlA: number, lvlB: number): number {
  const mid = (lvlA + lvlB) / 2,
    n = 90,
    radii: number[] = [];
  for (let k = 0; k < n; k++) {
    const a = (2 * Math.PI * (k + 0.5)) / n,
      c = Math.cos(a),
      s = Math.sin(a);
    let prev = at(luma, w, C + r0 * c, C + r0 * s);
    for (let r = r0 + 0.05; r <= r1; r += 0.05) {
      const v = at(luma, w, C + r * c, C + r * s);
      if ((prev - mid) * (v - mid) <= 0 && prev !== v) {
        radii.push(r - 0.05 + (0.05 * (mid - prev)) / (v - prev));
        break;
      }
      prev = v;
    }
  }
  expect(radii.length).toBeGreaterThan(80);
  return radii.reduce((x, y) => x + y, 0) / radii.length;
}

/** Apparent inner and outer radius of a centred fronto-parallel ring of nominal radii (ri, ro) px, at local mid-levels. */
function apparentRadii(luma: Uint8Array, w: number, ri: number, ro: number): { inner: number; outer: number; ratio: number } {
  const disc = at(luma, w, C, C),
    ring = at(luma, w, C + (ri + ro) / 2, C),
    paper = at(luma, w, C + ro * 1.22, C);
  const inner = edgeRadius(luma, w, ri * 0.5, (ri + ro) / 2, disc, ring);
  const outer = edgeRadius(luma, w, (ri + ro) / 2, ro * 1.2, ring, paper);
  return { inner, outer, ratio: inner / outer };
}

const photo = (o: Partial<PhotoOptions> & { objects: ScenePlanar[] }) => renderPhoto({ camera: cam, supersample: 4, ...o });

describe('renderPhoto defaults', () => {
  test('with no camera stage it is renderScene exactly; with the sRGB tone alone it is within 1 grey level', () => {
    const objects = [roundel(60), { kind: 'checker', position: [0.05, 0.05, 0.4], R: I, widthM: 0.04, heightM: 0.04 } as ScenePlanar];
    const a = renderScene({ camera: cam, objects, floorTexture: true, supersample: 4 });
    const b = photo({ objects, floorTexture: true });
    expect(Buffer.compare(Buffer.from(a.luma), Buffer.from(b.luma))).toBe(0);
    const c = photo({ objects, floorTexture: true, tone: 'srgb' });
    // Away from edges (3×3 flat in renderScene's frame): edge pixels differ, as they average in linear light.
    let maxFlat = 0,
      flat = 0;
    const W = cam.width;
    for (let y = 1; y < cam.height - 1; y++)
      for (let x = 1; x < W - 1; x++) {
        const p = y * W + x,
          v = a.luma[p];
        let same = true;
        for (let dy = -1; dy <= 1 && same; dy++)
          for (let dx = -1; dx <= 1; dx++)
            if (a.luma[p + dy * W + dx] !== v) {
              same = false;
              break;
            }
        if (!same) continue;
        flat++;
        maxFlat = Math.max(maxFlat, Math.abs(v - c.luma[p]));
      }
    expect(flat).toBeGreaterThan(10000);
    expect(maxFlat).toBeLessThanOrEqual(1);
  });
  test('bad options name the field', () => {
    expect(() => photo({ objects: [], tone: { gamma: 9 } })).toThrow(/tone/);
    expect(() => photo({ objects: [roundel(20)], colours: { 3: [1, 0, 0] } })).toThrow(/colours: 3/);
    expect(() => photo({ objects: [], bloom: { overexposure: 0.5, sigmaPx: 1 } })).toThrow(/bloom.overexposure/);
    expect(() => photo({ objects: [], motion: { objects: [2], velocityPxPerS: [1, 0], exposureMs: 1 } })).toThrow(/motion.objects/);
  });
});

describe('tone curves', () => {
  test('sRGB round trip, mid-grey 0.214 -> 0.5, gamma and filmic fix the ends; filmic slope at mid = its contrast', () => {
    for (const v of [0, 0.002, 0.04, 0.3, 0.9, 1]) expect(srgbToLinear(linearToSrgb(v))).toBeCloseTo(v, 9);
    expect(linearToSrgb(0.214)).toBeCloseTo(0.5, 3);
    const g = toneFunction({ gamma: 2.2 });
    expect(g(0)).toBe(0);
    expect(g(1)).toBe(1);
    expect(g(0.5 ** 2.2)).toBeCloseTo(0.5, 9);
    const f = toneFunction({ filmic: 1.6 }),
      m = inverseTone('srgb', 0.5),
      h = 1e-5;
    expect(f(m)).toBeCloseTo(0.5, 6);
    const slope = (f(m + h) - f(m - h)) / (linearToSrgb(m + h) - linearToSrgb(m - h));
    expect(slope).toBeCloseTo(1.6, 3);
  });
  test('an sRGB camera after a lens blur moves a black-on-white edge into the black by the predicted amount', () => {
    const sigma = 2,
      ro = 60,
      ri = ro * (0.05 / 0.122);
    const flat = apparentRadii(photo({ objects: [roundel(ro)], blurSigmaPx: sigma }).luma, cam.width, ri, ro);
    const toned = apparentRadii(photo({ objects: [roundel(ro)], blurSigmaPx: sigma, tone: 'srgb' }).luma, cam.width, ri, ro);
    const d = blurredEdgeShiftPx({ dark: 25, bright: 230, sigmaPx: sigma, tone: 'srgb' });
    expect(d).toBeGreaterThan(0.5);
    expect(toned.outer - flat.outer).toBeCloseTo(-d, 1);
    expect(toned.inner - flat.inner).toBeCloseTo(d, 1);
  });
});

describe('print: ink spread and bloom move the apparent inner/outer ratio', () => {
  const ro = 80,
    ri = ro * (0.05 / 0.122);
  test.each([-0.1, -0.05, 0.05, 0.1])('ink spread to a ratio change of %s, measured on the frame within 0.004', (change) => {
    const base = apparentRadii(photo({ objects: [roundel(ro)], blurSigmaPx: 0.8 }).luma, cam.width, ri, ro);
    const m = inkSpread(roundel(ro), change);
    const spread = apparentRadii(photo({ objects: [m], blurSigmaPx: 0.8 }).luma, cam.width, ri, ro);
    expect(spread.ratio / base.ratio - 1).toBeCloseTo(change, 2);
    expect(Math.abs(spread.ratio / base.ratio - 1 - change)).toBeLessThan(0.004);
    expect(base.ratio).toBeCloseTo(0.05 / 0.122, 2);
  });
  test('bloom: over-exposure ×2 spread by σ 2 px thins the black ring by the predicted edge shift, ratio +5..15 %', () => {
    const sigma = 2,
      g = 2;
    const base = apparentRadii(photo({ objects: [roundel(ro)], tone: 'srgb', blurSigmaPx: 0.5 }).luma, cam.width, ri, ro);
    const bloomed = apparentRadii(
      photo({ objects: [roundel(ro)], tone: 'srgb', blurSigmaPx: 0.5, bloom: { overexposure: g, sigmaPx: sigma } }).luma,
      cam.width,
      ri,
      ro,
    );
    const d =
      blurredEdgeShiftPx({ dark: 25, bright: 230, sigmaPx: Math.hypot(sigma, 0.5), exposure: g, tone: 'srgb' }) -
      blurredEdgeShiftPx({ dark: 25, bright: 230, sigmaPx: 0.5, tone: 'srgb' });
    // within 0.1 px: the straight-edge prediction ignores the edge's curvature (~σ²/2R)
    expect(Math.abs(base.outer - bloomed.outer - d)).toBeLessThan(0.1);
    expect(Math.abs(bloomed.inner - base.inner - d)).toBeLessThan(0.1);
    const change = bloomed.ratio / base.ratio - 1;
    expect(change).toBeGreaterThan(0.05);
    expect(change).toBeLessThan(0.15);
  });
});

describe('light and noise', () => {
  test('vignetting: the corner of a flat frame gets 1 − v of the centre', () => {
    const f = photo({ objects: [], background: 200, vignette: 0.5 });
    expect(f.luma[Math.round(C) * cam.width + Math.round(C)]).toBe(200);
    expect(f.luma[0]).toBeCloseTo(200 * (1 - 0.5 * ((C * C * 2) / (200 * 200 * 2))), -0.5);
  });
  test('low light: exposure 0.4 dims a grey 150 print to 60; read σ 6 + shot 1.5 give a noise of √(36 + 1.5·60)', () => {
    const f = photo({ objects: [], background: 150, exposure: 0.4, noiseSigma: 6, shotNoise: 1.5, seed: 5 });
    let s = 0,
      s2 = 0;
    for (const v of f.luma) {
      s += v;
      s2 += v * v;
    }
    const mean = s / f.luma.length,
      sd = Math.sqrt(s2 / f.luma.length - mean * mean);
    expect(mean).toBeCloseTo(60, 0);
    expect(sd / Math.sqrt(36 + 1.5 * 60)).toBeCloseTo(1, 1);
  });
});
