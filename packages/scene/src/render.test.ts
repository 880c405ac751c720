import { describe, expect, it } from 'vitest';
import { renderScene } from './render.ts';
import { makeCamera } from './camera.ts';
import { rotationFromTiltYaw, facingCamera } from './pose.ts';
import type { CameraModel, ScenePlanar, Vec3 } from './types.ts';

const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
const cam640: CameraModel = { width: 640, height: 480, fx: 600, fy: 600, cx: 319.5, cy: 239.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0 };
const distorted: CameraModel = {
  width: 640,
  height: 480,
  fx: 520,
  fy: 525,
  cx: 322.3,
  cy: 236.8,
  k1: -0.28,
  k2: 0.09,
  p1: 0.0012,
  p2: -0.0007,
  k3: -0.01,
};

/** Independent OpenCV forward projection written out directly from the contract formula. */
function forward(c: CameraModel, P: Vec3): [number, number] {
  const x = P[0] / P[2],
    y = P[1] / P[2];
  const r2 = x * x + y * y,
    r4 = r2 * r2,
    r6 = r4 * r2;
  const radial = 1 + c.k1 * r2 + c.k2 * r4 + c.k3 * r6;
  const xd = x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
  const yd = y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
  return [c.fx * xd + c.cx, c.fy * yd + c.cy];
}

/** Darkness-weighted centroid (255 - v) in a square window. */
function darkCentroid(luma: Uint8Array, w: number, u: number, v: number, r: number, white = 255): [number, number] {
  let s = 0,
    su = 0,
    sv = 0;
  for (let j = Math.round(v) - r; j <= Math.round(v) + r; j++)
    for (let i = Math.round(u) - r; i <= Math.round(u) + r; i++) {
      const d = white - luma[j * w + i];
      s += d;
      su += d * i;
      sv += d * j;
    }
  return [su / s, sv / s];
}

describe('renderScene geometry', () => {
  it('projects a fronto-parallel marker on the optical axis to (cx, cy), with and without distortion', () => {
    for (const camera of [cam640, distorted]) {
      const f = renderScene({ camera, objects: [{ kind: 'roundel', position: [0, 0, 1], R: I }] });
      expect(f.truth[0].centrePx[0]).toBeCloseTo(camera.cx, 12);
      expect(f.truth[0].centrePx[1]).toBeCloseTo(camera.cy, 12);
      expect(f.truth[0].visible).toBe(true);
    }
  });

  it('renders ink inside the annulus and paper inside the disc', () => {
    const f = renderScene({ camera: cam640, objects: [{ kind: 'roundel', position: [0, 0, 0.5], R: I }] });
    const rOut = (0.061 * 600) / 0.5,
      rIn = (0.025 * 600) / 0.5; // 73.2 px, 30 px
    let ring = 0,
      nr = 0,
      disc = 0,
      nd = 0;
    for (let j = 0; j < 480; j++)
      for (let i = 0; i < 640; i++) {
        const r = Math.hypot(i - 319.5, j - 239.5);
        if (r > rIn + 2 && r < rOut - 2) {
          ring += f.luma[j * 640 + i];
          nr++;
        }
        if (r < rIn - 2) {
          disc += f.luma[j * 640 + i];
          nd++;
        }
      }
    expect(Math.abs(ring / nr - 25)).toBeLessThan(0.5);
    expect(Math.abs(disc / nd - 230)).toBeLessThan(0.5);
  });

  it('dark area of a fronto-parallel ring matches pi (R^2 - r^2) (f/Z)^2 within 0.5%', () => {
    // Background = paper, so 128 is the midpoint of both edges.
    for (const [z, ox] of [
      [0.5, 0],
      [0.6, 0.013],
      [0.75, -0.031],
    ] as const) {
      const f = renderScene({
        camera: cam640,
        background: 230,
        objects: [{ kind: 'ring', position: [ox, 0.007, z], R: I, outerDiameterM: 0.122, innerDiameterM: 0.05 }],
      });
      let dark = 0;
      for (let p = 0; p < f.luma.length; p++) if (f.luma[p] < 128) dark++;
      const expected = Math.PI * (0.061 ** 2 - 0.025 ** 2) * (600 / z) ** 2;
      expect(Math.abs(dark / expected - 1)).toBeLessThan(0.005);
    }
  });

  it('integrated ink coverage of small rings matches the analytic area within 0.05%', () => {
    for (const [z, ox] of [
      [1.1, 0.013],
      [2.3, -0.031],
      [1.5, 0.002],
    ] as const) {
      const f = renderScene({
        camera: cam640,
        background: 230,
        objects: [{ kind: 'ring', position: [ox, 0.007, z], R: I, outerDiameterM: 0.122, innerDiameterM: 0.05 }],
      });
      let cover = 0;
      for (let p = 0; p < f.luma.length; p++) cover += (230 - f.luma[p]) / 205;
      const expected = Math.PI * (0.061 ** 2 - 0.025 ** 2) * (600 / z) ** 2;
      expect(Math.abs(cover / expected - 1)).toBeLessThan(0.0005);
    }
  });

  it('truth centrePx equals an independent forward projection for tilted off-axis markers', () => {
    const objects: ScenePlanar[] = [
      { kind: 'roundel', position: [0.31, -0.18, 1.4], R: rotationFromTiltYaw(0.7, 0.4, 1.1) },
      { kind: 'roundel', position: [-0.45, 0.25, 1.2], R: facingCamera([-0.45, 0.25, 1.2], 0.5, 2, 0) },
    ];
    const f = renderScene({ camera: distorted, objects, supersample: 1 });
    for (let k = 0; k < 2; k++) {
      const [u, v] = forward(distorted, objects[k].position);
      expect(Math.abs(f.truth[k].centrePx[0] - u)).toBeLessThan(1e-9);
      expect(Math.abs(f.truth[k].centrePx[1] - v)).toBeLessThan(1e-9);
      const n = f.truth[k].normal,
        p = f.truth[k].position;
      expect(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]).toBeLessThan(0); // normal points toward the camera
    }
  });

  it('renders an off-axis dot where the forward distortion puts it', () => {
    const pts: [number, number][] = [
      [0.42, -0.27],
      [-0.5, 0.33],
      [0.05, 0.38],
    ];
    const objects: ScenePlanar[] = pts.map(([x, y]) => ({ kind: 'disc', position: [x, y, 1], R: I, outerDiameterM: 0.006 }));
    const f = renderScene({ camera: distorted, objects, background: 255, ink: 0, supersample: 8 });
    for (const o of objects) {
      const [u, v] = forward(distorted, o.position);
      const ideal = forward({ ...distorted, k1: 0, k2: 0, k3: 0, p1: 0, p2: 0 }, o.position);
      expect(Math.hypot(u - ideal[0], v - ideal[1])).toBeGreaterThan(5); // the distortion matters here
      const [cu, cv] = darkCentroid(f.luma, 640, u, v, 5);
      expect(Math.hypot(cu - u, cv - v)).toBeLessThan(0.03);
    }
  });

  it('outer moment ellipse of a fronto-parallel on-axis marker is a circle of radius R f / Z', () => {
    const f = renderScene({ camera: cam640, objects: [{ kind: 'roundel', position: [0, 0, 0.8], R: I }] });
    const t = f.truth[0],
      rPx = (0.061 * 600) / 0.8;
    expect(t.outerEllipsePx.a).toBeCloseTo(rPx, 2);
    expect(t.outerEllipsePx.b).toBeCloseTo(rPx, 2);
    expect(t.outerRadiusPx).toBeCloseTo(rPx, 2);
    expect(t.outerEllipsePx.cx).toBeCloseTo(319.5, 6);
    expect(t.innerEllipsePx.a).toBeCloseTo((0.025 * 600) / 0.8, 2);
  });

  it('orients the moment ellipse along the foreshortening (angle convention of the contracts)', () => {
    const aboutY = renderScene({
      camera: cam640,
      objects: [{ kind: 'roundel', position: [0, 0, 1], R: rotationFromTiltYaw(0.8, Math.PI / 2) }],
    }).truth[0];
    const aboutX = renderScene({ camera: cam640, objects: [{ kind: 'roundel', position: [0, 0, 1], R: rotationFromTiltYaw(0.8, 0) }] })
      .truth[0];
    const diag = renderScene({
      camera: cam640,
      objects: [{ kind: 'roundel', position: [0, 0, 1], R: rotationFromTiltYaw(0.8, -Math.PI / 4) }],
    }).truth[0];
    expect(aboutY.outerEllipsePx.angle).toBeCloseTo(Math.PI / 2, 3); // squeezed in u → major axis along v
    expect(aboutX.outerEllipsePx.angle).toBeCloseTo(0, 3);
    expect(diag.outerEllipsePx.angle).toBeCloseTo(-Math.PI / 4, 3); // the tilt axis keeps its length: major axis
    expect(aboutY.outerEllipsePx.b / aboutY.outerEllipsePx.a).toBeCloseTo(Math.cos(0.8), 2);
  });

  it('reports the perspective offset: the outer ellipse centre of a tilted marker is not its projected centre', () => {
    const f = renderScene({
      camera: cam640,
      objects: [{ kind: 'roundel', position: [0.1, 0, 0.4], R: rotationFromTiltYaw(1.0, Math.PI / 2) }],
    });
    const t = f.truth[0];
    const off = Math.hypot(t.outerEllipsePx.cx - t.centrePx[0], t.outerEllipsePx.cy - t.centrePx[1]);
    expect(off).toBeGreaterThan(0.3);
    expect(off).toBeLessThan(10);
  });

  it('gives circleGrid dot centres that match the rendered dots', () => {
    const o: ScenePlanar = {
      kind: 'circleGrid',
      position: [0.02, -0.01, 0.6],
      R: rotationFromTiltYaw(0.35, 0.3, 0.05),
      rows: 4,
      cols: 5,
      spacingM: 0.02,
      dotDiameterM: 0.01,
    };
    const f = renderScene({ camera: distorted, objects: [o], paper: 255, ink: 0, background: 255 });
    const g = f.grids[0];
    expect(g.imagePointsPx.length).toBe(20);
    expect(g.objectPointsM[6]).toEqual([0.02 * 3, 0.02, 0]); // (i=1, j=1) → ((2j + 1) s, s)
    expect(g.inFrame).toBe(true);
    for (const [u, v] of g.imagePointsPx) {
      const [cu, cv] = darkCentroid(f.luma, 640, u, v, 6);
      expect(Math.hypot(cu - u, cv - v)).toBeLessThan(0.15); // perspective bias of a 4-px dot is < 0.1 px
    }
  });

  it('nearest object wins and an occluder in front makes the marker invisible', () => {
    const marker: ScenePlanar = { kind: 'roundel', position: [0, 0, 1], R: I };
    const front: ScenePlanar = { kind: 'occluder', position: [0.06, 0, 0.9], R: I, widthM: 0.06, heightM: 0.06, grey: 90 };
    const behind: ScenePlanar = { kind: 'occluder', position: [0.06, 0, 1.1], R: I, widthM: 0.06, heightM: 0.06, grey: 90 };
    const a = renderScene({ camera: cam640, objects: [marker, front] });
    const b = renderScene({ camera: cam640, objects: [marker, behind] });
    const u = Math.round(319.5 + (0.06 * 600) / 0.9),
      v = 240;
    expect(a.luma[v * 640 + u]).toBe(90);
    expect(b.luma[v * 640 + u]).not.toBe(90);
    expect(a.truth[0].visible).toBe(false);
    expect(a.truth[0].occludedFraction).toBeGreaterThan(0);
    expect(b.truth[0].visible).toBe(true);
  });

  it('marks markers partly outside the frame as not visible', () => {
    const f = renderScene({ camera: cam640, objects: [{ kind: 'roundel', position: [0.55, 0, 1], R: I }] });
    expect(f.truth[0].inFrame).toBe(false);
    expect(f.truth[0].visible).toBe(false);
  });

  it('adaptive sampling matches full supersampling', () => {
    const objects: ScenePlanar[] = [
      { kind: 'roundel', position: [0.05, 0.02, 0.7], R: rotationFromTiltYaw(0.6, 1, 0.3) },
      { kind: 'strokes', position: [-0.15, -0.1, 0.6], R: I, text: 'OCDeo80', letterHeightM: 0.03 },
      { kind: 'holedSquare', position: [0.2, 0.15, 0.8], R: rotationFromTiltYaw(0.3, 0, 0.4), holeShape: 'square' },
      { kind: 'checker', position: [-0.2, 0.15, 0.9], R: rotationFromTiltYaw(0.5, 2, 0.3), widthM: 0.1, heightM: 0.08, squareM: 0.02 },
      { kind: 'occluder', position: [0.04, 0.0, 0.65], R: rotationFromTiltYaw(0.2, 1, 0.7), widthM: 0.03, heightM: 0.05 },
    ];
    const a = renderScene({ camera: distorted, objects });
    const b = renderScene({ camera: distorted, objects, adaptive: false });
    let maxDiff = 0,
      sum = 0;
    for (let p = 0; p < a.luma.length; p++) {
      const d = Math.abs(a.luma[p] - b.luma[p]);
      maxDiff = Math.max(maxDiff, d);
      sum += d;
    }
    expect(sum / a.luma.length).toBeLessThan(0.001);
    expect(maxDiff).toBeLessThanOrEqual(3);
  });

  it('renders every object kind', () => {
    const kinds: ScenePlanar[] = [
      { kind: 'roundel', position: [-0.2, -0.12, 1], R: I },
      { kind: 'ring', position: [0, -0.12, 1], R: I, outerDiameterM: 0.08, innerDiameterM: 0.02, paperM: 0.1 },
      { kind: 'disc', position: [0.2, -0.12, 1], R: I, outerDiameterM: 0.06 },
      { kind: 'holedSquare', position: [-0.2, 0.08, 1], R: I },
      { kind: 'strokes', position: [0, 0.08, 1], R: I, text: 'O8e' },
      { kind: 'circleGrid', position: [0.2, 0.08, 1], R: I, rows: 3, cols: 3 },
      { kind: 'paper', position: [0, 0.2, 1], R: I, widthM: 0.1, heightM: 0.03 },
      { kind: 'checker', position: [-0.2, 0.2, 1], R: I, widthM: 0.08, heightM: 0.04, squareM: 0.01 },
      { kind: 'occluder', position: [0.2, 0.2, 1], R: I, widthM: 0.08, heightM: 0.04 },
    ];
    const f = renderScene({ camera: cam640, objects: kinds, background: 128 });
    for (const o of kinds) {
      const u = Math.round(319.5 + (o.position[0] * 600) / 1),
        v = Math.round(239.5 + (o.position[1] * 600) / 1);
      let lo = 255,
        hi = 0;
      for (let j = v - 20; j <= v + 20; j++)
        for (let i = u - 20; i <= u + 20; i++) {
          lo = Math.min(lo, f.luma[j * 640 + i]);
          hi = Math.max(hi, f.luma[j * 640 + i]);
        }
      expect(hi - lo, o.kind).toBeGreaterThan(30); // something other than the flat background is there
    }
    expect(f.truth.length).toBe(1);
    expect(f.grids.length).toBe(1);
  });
});

describe('renderScene degradations', () => {
  const objects: ScenePlanar[] = [{ kind: 'roundel', position: [0, 0, 0.8], R: I }];

  it('is deterministic for a seed and differs across seeds', () => {
    const camera = { ...cam640, width: 320, height: 240, cx: 159.5, cy: 119.5, fx: 300, fy: 300, k1: -0.1 };
    const o = { camera, objects, noiseSigma: 4, floorTexture: true, blurSigmaPx: 0.8, jpegQuality: 70, motionBlur: { dxPx: 3, dyPx: 1 } };
    const a = renderScene({ ...o, seed: 5 }),
      b = renderScene({ ...o, seed: 5 }),
      c = renderScene({ ...o, seed: 6 });
    expect(Buffer.from(a.luma).equals(Buffer.from(b.luma))).toBe(true);
    expect(Buffer.from(a.luma).equals(Buffer.from(c.luma))).toBe(false);
  });

  it('adds Gaussian noise of the requested sigma', () => {
    const f = renderScene({ camera: cam640, objects: [], background: 128, noiseSigma: 5 });
    let s = 0,
      s2 = 0;
    for (const v of f.luma) {
      s += v;
      s2 += v * v;
    }
    const n = f.luma.length,
      mean = s / n,
      sd = Math.sqrt(s2 / n - mean * mean);
    expect(Math.abs(mean - 128)).toBeLessThan(0.1);
    expect(Math.abs(sd - 5)).toBeLessThan(0.1);
  });

  it('applies a linear lighting gradient from fromGain to toGain', () => {
    const f = renderScene({ camera: cam640, objects: [], background: 200, gradient: { fromGain: 0.3, toGain: 1.2 } });
    expect(f.luma[100 * 640]).toBe(60);
    expect(f.luma[100 * 640 + 639]).toBe(240);
    expect(f.luma[100 * 640 + 320]).toBeCloseTo(200 * (0.3 + 0.9 * (320 / 639)), -0.5);
  });

  it('clips over-exposure at 255 and applies gain/offset, contrast and vignette', () => {
    const over = renderScene({ camera: cam640, objects, gain: 2 });
    const centre = over.luma[240 * 640 + 320]; // white disc 230 * 2
    expect(centre).toBe(255);
    const low = renderScene({ camera: cam640, objects, contrast: 0.2 });
    const ringV = low.luma[240 * 640 + 320 + 32],
      discV = low.luma[240 * 640 + 320];
    expect(discV - ringV).toBe(Math.round(128 + 102 * 0.2) - Math.round(128 - 103 * 0.2));
    const vig = renderScene({ camera: cam640, objects: [], background: 200, vignette: 0.5 });
    expect(vig.luma[0]).toBeLessThan(110);
    expect(vig.luma[240 * 640 + 320]).toBe(200);
  });

  it('blurs optically and by motion while preserving mean brightness', () => {
    const sharp = renderScene({ camera: cam640, objects, background: 128 });
    const blurred = renderScene({ camera: cam640, objects, background: 128, blurSigmaPx: 2 });
    const moved = renderScene({ camera: cam640, objects, background: 128, motionBlur: { dxPx: 12, dyPx: 0 } });
    const sub = renderScene({
      camera: cam640,
      objects,
      background: 128,
      motionBlur: { velocityMps: [0.5, 0, 0], exposureMs: 20, steps: 6 },
    });
    const mean = (l: Uint8Array): number => l.reduce((a, b) => a + b, 0) / l.length;
    const maxStep = (l: Uint8Array): number => {
      let m = 0;
      for (let i = 1; i < 640; i++) m = Math.max(m, Math.abs(l[240 * 640 + i] - l[240 * 640 + i - 1]));
      return m;
    };
    for (const f of [blurred, moved]) expect(Math.abs(mean(f.luma) - mean(sharp.luma))).toBeLessThan(0.3);
    expect(maxStep(sharp.luma)).toBeGreaterThan(150);
    expect(maxStep(blurred.luma)).toBeLessThan(50);
    expect(maxStep(moved.luma)).toBeLessThan(25);
    expect(maxStep(sub.luma)).toBeLessThan(60); // 0.5 m/s × 20 ms at 0.8 m ≈ 7.5 px of smear in 6 steps
    // The vertical edges are not smeared by horizontal motion.
    expect(Math.abs(moved.luma[(240 - 52) * 640 + 320] - sharp.luma[(240 - 52) * 640 + 320])).toBeLessThan(3);
  });

  it('rejects bad options with a message naming the option', () => {
    expect(() => renderScene({ camera: cam640, objects, supersample: 0 })).toThrow(/supersample/);
    expect(() => renderScene({ camera: { ...cam640, fx: -1 }, objects })).toThrow(/camera\.fx/);
    expect(() => renderScene({ camera: cam640, objects: [{ kind: 'blob' as 'disc', position: [0, 0, 1], R: I }] })).toThrow(
      /objects\[0\]\.kind/,
    );
    expect(() =>
      renderScene({ camera: cam640, objects: [{ kind: 'roundel', position: [0, 0, 1], R: [1, 0, 0, 0, 2, 0, 0, 0, 1] }] }),
    ).toThrow(/objects\[0\]\.R/);
    expect(() =>
      renderScene({ camera: cam640, objects: [{ kind: 'ring', position: [0, 0, 1], R: I, outerDiameterM: 0.05, innerDiameterM: 0.06 }] }),
    ).toThrow(/innerDiameterM/);
    expect(() => renderScene({ camera: cam640, objects, jpegQuality: 0 })).toThrow(/jpegQuality/);
  });
});

describe('makeCamera', () => {
  it('builds a centred pinhole camera from a field of view', () => {
    const c = makeCamera(1280, 720, { hfovDeg: 90 });
    expect(c.fx).toBeCloseTo(640, 9);
    expect(c.cx).toBe(639.5);
  });
});

describe('a roundel bent over a cylinder (bendRadiusM)', () => {
  /** Half-widths (px) of the dark ring's outer edge along the image row and column through the centre pixel. */
  function outerHalfWidths(bendRadiusM?: number): [number, number] {
    const o: ScenePlanar = { kind: 'roundel', position: [0, 0, 1], R: I, paperM: 0.15, bendRadiusM };
    const f = renderScene({ camera: cam640, objects: [o], supersample: 4, background: 120 });
    const dark = (x: number, y: number) => f.luma[y * 640 + x] < 128;
    let ux = 0,
      uy = 0;
    for (let x = 320; x < 640 && (dark(x, 240) || x < 340); x++) if (dark(x, 240)) ux = x - 319.5;
    for (let y = 240; y < 480 && (dark(320, y) || y < 260); y++) if (dark(320, y)) uy = y - 239.5;
    return [ux, uy];
  }
  it('squeezes the print across the bend by r sin(s / r) and leaves it along the axis; rejects a radius under half the print', () => {
    const [fx, fy] = outerHalfWidths();
    const [bx, by] = outerHalfWidths(0.08);
    // flat: the 61 mm outer radius at 1 m and fx 600 is 36.6 px both ways (to the last dark pixel's centre: within 1.5 px)
    expect(Math.abs(fx - 36.6)).toBeLessThan(1.5);
    expect(Math.abs(fy - 36.6)).toBeLessThan(1.5);
    expect(by).toBe(fy);
    // bent: 0.08 sin(0.061 / 0.08) = 55.2 mm across the bend, 33.1 px
    expect(Math.abs(bx - fx * ((0.08 / 0.061) * Math.sin(0.061 / 0.08)))).toBeLessThan(1);
    expect(fx - bx).toBeGreaterThan(2.5);
    const objects: ScenePlanar[] = [{ kind: 'roundel', position: [0, 0, 1], R: I, paperM: 0.2, bendRadiusM: 0.05 }];
    expect(() => renderScene({ camera: cam640, objects })).toThrow(/bendRadiusM/);
  });
});
