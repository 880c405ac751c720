import { describe, expect, it } from 'vitest';
import type { CameraModel, Vec3 } from './types.ts';
import { projectPoint } from './camera.ts';
import { ellipseToPose } from './circle-pose.ts';
import { fitEllipse, sampleEllipse } from './conic.ts';
import { cross3, dot3, norm3, sub3 } from './linalg.ts';
import { cam720, projectCircleExact, projectCircleFitted, tiltedNormal } from './test-utils.ts';

const OUTER = 0.122;
const INNER = 0.05;
const deg = Math.PI / 180;

/** Angle between unit vectors, accurate for tiny angles. */
function angle(a: Vec3, b: Vec3): number {
  return Math.atan2(norm3(cross3(a, b)), dot3(a, b));
}

/** Marker centres spread over the frame at distance d (as z), with various tilts and azimuths. */
function cases(): { centre: Vec3; normal: Vec3; d: number; tiltDeg: number }[] {
  const out = [];
  const spots: [number, number][] = [
    [0, 0],
    [0.25, -0.15],
    [-0.3, 0.2],
    [0.45, 0.25],
  ];
  let k = 0;
  for (const d of [0.5, 1, 2, 4]) {
    for (const tiltDeg of [0, 15, 30, 45, 60]) {
      const [sx, sy] = spots[k % spots.length];
      const centre: Vec3 = [sx * d, sy * d, d];
      out.push({ centre, normal: tiltedNormal(centre, tiltDeg * deg, 0.4 + 1.3 * k), d, tiltDeg });
      k++;
    }
  }
  return out;
}

describe('ellipseToPose without distortion (exact ellipses)', () => {
  for (const c of cases()) {
    it(`d=${c.d} m, tilt=${c.tiltDeg}°: centre 1e-6 relative, normal, centrePx ≤ 1e-3 px`, () => {
      const outer = projectCircleExact(cam720, c.centre, c.normal, OUTER / 2);
      const inner = projectCircleExact(cam720, c.centre, c.normal, INNER / 2);
      // Noise-free data: pixelNoisePx 0 lets the inner-ellipse cue decide whenever it is non-zero.
      const p = ellipseToPose(cam720, outer, OUTER, { inner, innerDiameterM: INNER, pixelNoisePx: 0 });
      expect(norm3(sub3(p.position, c.centre)) / norm3(c.centre)).toBeLessThan(1e-6);
      expect(angle(p.normal, c.normal)).toBeLessThan(1e-6);
      expect(dot3(p.normal, p.position)).toBeLessThan(0);
      expect(p.distanceM).toBeCloseTo(norm3(c.centre), 6);
      const truePx = projectPoint(cam720, c.centre);
      expect(Math.hypot(p.centrePx[0] - truePx[0], p.centrePx[1] - truePx[1])).toBeLessThan(1e-3);
      // The alternative is the mirror solution: same distance to the plane, different normal (unless fronto-parallel).
      if (c.tiltDeg >= 15) expect(angle(p.alternative.normal, c.normal)).toBeGreaterThan(5 * deg);
      // With the default 0.1 px edge noise: the right solution, or a flagged ambiguity with the right one as alternative.
      const q = ellipseToPose(cam720, outer, OUTER, { inner });
      if (c.tiltDeg >= 15 && c.d <= 2) expect(q.ambiguous).toBe(false);
      const qPos = q.ambiguous && angle(q.normal, c.normal) > 1e-6 ? q.alternative.position : q.position;
      expect(norm3(sub3(qPos, c.centre)) / norm3(c.centre)).toBeLessThan(1e-6);
    });
  }

  it('the ellipse centre is pixels away from centrePx on a close oblique view', () => {
    const centre: Vec3 = [0.2, 0.1, 0.5];
    const normal = tiltedNormal(centre, 50 * deg, 0.3);
    const outer = projectCircleExact(cam720, centre, normal, OUTER / 2);
    const p = ellipseToPose(cam720, outer, OUTER);
    const truePx = projectPoint(cam720, centre);
    expect(Math.hypot(outer.cx - truePx[0], outer.cy - truePx[1])).toBeGreaterThan(3);
    expect(Math.hypot(p.centrePx[0] - truePx[0], p.centrePx[1] - truePx[1])).toBeLessThan(1e-6);
  });

  it('resolves the ambiguity with the inner ellipse at tilts ≥ 15° and distances ≤ 2 m, over many azimuths', () => {
    let wrong = 0;
    let flagged = 0;
    let total = 0;
    for (const d of [0.5, 1, 1.5, 2]) {
      for (const tiltDeg of [15, 20, 30, 45, 60, 70]) {
        for (let az = 0; az < 12; az++) {
          for (const [sx, sy] of [
            [0, 0],
            [0.4, 0.2],
            [-0.5, -0.3],
          ]) {
            const centre: Vec3 = [sx * d, sy * d, d];
            const normal = tiltedNormal(centre, tiltDeg * deg, (az * Math.PI) / 6);
            const outer = projectCircleExact(cam720, centre, normal, OUTER / 2);
            const inner = projectCircleExact(cam720, centre, normal, INNER / 2);
            const p = ellipseToPose(cam720, outer, OUTER, { inner });
            total++;
            if (angle(p.normal, normal) > 1e-5) wrong++;
            if (p.ambiguous) flagged++;
          }
        }
      }
    }
    expect(total).toBe(864);
    expect(wrong).toBe(0);
    expect(flagged).toBe(0);
  });

  it('without the inner ellipse: flags the ambiguity and prefers the normal closest to −z', () => {
    const centre: Vec3 = [0.3, 0.1, 1.5];
    const normal = tiltedNormal(centre, 30 * deg, 1);
    const outer = projectCircleExact(cam720, centre, normal, OUTER / 2);
    const p = ellipseToPose(cam720, outer, OUTER);
    expect(p.ambiguous).toBe(true);
    expect(-p.normal[2]).toBeGreaterThanOrEqual(-p.alternative.normal[2]);
    const hit = Math.min(angle(p.normal, normal), angle(p.alternative.normal, normal));
    expect(hit).toBeLessThan(1e-6);
  });

  it('far and nearly fronto-parallel: ambiguous, both solutions exposed, positions within 1 mm', () => {
    const centre: Vec3 = [0.1, 0.1, 4];
    const normal = tiltedNormal(centre, 5 * deg, 2);
    const outer = projectCircleExact(cam720, centre, normal, OUTER / 2);
    const inner = projectCircleExact(cam720, centre, normal, INNER / 2);
    const p = ellipseToPose(cam720, outer, OUTER, { inner });
    expect(p.ambiguous).toBe(true);
    expect(norm3(sub3(p.position, p.alternative.position))).toBeLessThan(1e-3);
  });

  it('stdM follows d·σ/r in range and d·σ_c/f laterally, and scales with pixelNoisePx', () => {
    const near: Vec3 = [0, 0, 1];
    const far: Vec3 = [0, 0, 2];
    const n: Vec3 = [0, 0, -1];
    const pn = ellipseToPose(cam720, projectCircleExact(cam720, near, n, OUTER / 2), OUTER);
    const pf = ellipseToPose(cam720, projectCircleExact(cam720, far, n, OUTER / 2), OUTER);
    // On the optical axis z is the range: σ_z ∝ d/r^1.5 ∝ d^2.5 → ×2^2.5 from 1 m to 2 m; lateral ∝ d/√r → ×2^1.5.
    expect(pf.stdM[2] / pn.stdM[2]).toBeCloseTo(2 ** 2.5, 6);
    expect(pf.stdM[0] / pn.stdM[0]).toBeCloseTo(2 ** 1.5, 6);
    expect(pn.stdM[0]).toBeCloseTo(pn.stdM[1], 12);
    const p2 = ellipseToPose(cam720, projectCircleExact(cam720, near, n, OUTER / 2), OUTER, { pixelNoisePx: 0.2 });
    expect(p2.stdM[2] / pn.stdM[2]).toBeCloseTo(2, 12);
  });

  it('stdM matches a Monte-Carlo of noisy edge fits within a factor 1.6', () => {
    let seed = 12345;
    const rnd = () => (seed = (seed * 16807) % 2147483647) / 2147483647;
    const gauss = () => Math.sqrt(-2 * Math.log(rnd())) * Math.cos(2 * Math.PI * rnd());
    const centre: Vec3 = [0.4, -0.2, 2];
    const normal = tiltedNormal(centre, 30 * deg, 0.5);
    const outer = projectCircleExact(cam720, centre, normal, OUTER / 2);
    const sigma = 0.1;
    const nPts = Math.round(2 * Math.PI * Math.sqrt((outer.a ** 2 + outer.b ** 2) / 2));
    const sq: Vec3 = [0, 0, 0];
    const trials = 200;
    for (let t = 0; t < trials; t++) {
      const pts = sampleEllipse(outer, nPts).map(([u, v]): [number, number] => {
        const du = u - outer.cx;
        const dv = v - outer.cy;
        const r = Math.hypot(du, dv);
        const g = gauss() * sigma;
        return [u + (g * du) / r, v + (g * dv) / r];
      });
      const p = ellipseToPose(cam720, fitEllipse(pts), OUTER);
      for (let k = 0; k < 3; k++) sq[k] += (p.position[k] - centre[k]) ** 2;
    }
    const predicted = ellipseToPose(cam720, outer, OUTER, { pixelNoisePx: sigma }).stdM;
    for (let k = 0; k < 3; k++) {
      const ratio = Math.sqrt(sq[k] / trials) / predicted[k];
      expect(ratio).toBeGreaterThan(1 / 1.6);
      expect(ratio).toBeLessThan(1.6);
    }
  });

  it('rejects bad arguments with clear errors', () => {
    const outer = projectCircleExact(cam720, [0, 0, 1], [0, 0, -1], OUTER / 2);
    expect(() => ellipseToPose(cam720, outer, 0)).toThrow(/outerDiameterM must be a finite number > 0/);
    expect(() => ellipseToPose(cam720, { ...outer, a: -1 }, OUTER)).toThrow(/outer\.a and outer\.b must be > 0/);
    expect(() => ellipseToPose(cam720, { ...outer, cx: NaN }, OUTER)).toThrow(/outer\.cx must be a finite number/);
    expect(() => ellipseToPose(cam720, outer, OUTER, { pixelNoisePx: -1 })).toThrow(/pixelNoisePx/);
    expect(() => ellipseToPose(cam720, outer, OUTER, { innerDiameterM: 0.2 })).toThrow(/innerDiameterM must be in/);
    expect(() => ellipseToPose({ ...cam720, fx: 0 }, outer, OUTER)).toThrow(/camera\.fx must be > 0/);
    const folded = { ...cam720, k1: -0.5 };
    expect(() => ellipseToPose(folded, { cx: 20, cy: 20, a: 15, b: 10, angle: 0 }, OUTER)).toThrow(/distortion model cannot be inverted/);
  });
});

describe('ellipseToPose with lens distortion', () => {
  const cams: [string, CameraModel][] = [
    ['k1=-0.2', { ...cam720, k1: -0.2 }],
    ['k1=-0.3,k2=0.1,p1,p2', { ...cam720, k1: -0.3, k2: 0.1, p1: 0.001, p2: -0.001 }],
    ['k1=0.1,k3=0.02', { ...cam720, k1: 0.1, k2: -0.02, k3: 0.02 }],
  ];
  for (const [name, cam] of cams) {
    it(`${name}: pose from the distortion-fitted ellipse within the model-error budget`, () => {
      // Worst errors per regime: [relative position, normal (rad), centrePx (px)].
      const close = [0, 0, 0]; // d = 0.5 m (marker up to ~300 px wide)
      const mid = [0, 0, 0]; // d >= 1 m
      const tilted = [0, 0, 0]; // d >= 1 m and tilt >= 20°
      for (const d of [0.5, 1, 2, 4]) {
        for (const tiltDeg of [0, 20, 45, 60]) {
          for (const [sx, sy] of [
            [0, 0],
            [0.45, 0.25],
            [-0.5, 0.3],
          ]) {
            const centre: Vec3 = [sx * d, sy * d, d];
            const normal = tiltedNormal(centre, tiltDeg * deg, 0.7 + d);
            const outer = projectCircleFitted(cam, centre, normal, OUTER / 2);
            const inner = projectCircleFitted(cam, centre, normal, INNER / 2);
            const res = ellipseToPose(cam, outer, OUTER, { inner });
            if (tiltDeg >= 20 && d <= 2) expect(res.ambiguous).toBe(false);
            // A flagged ambiguity (far, or nearly fronto-parallel) is judged by the better of the two solutions.
            const p = res.ambiguous && angle(res.alternative.normal, normal) < angle(res.normal, normal) ? res.alternative : res;
            const truePx = projectPoint(cam, centre);
            const err = [
              norm3(sub3(p.position, centre)) / d,
              angle(p.normal, normal),
              Math.hypot(p.centrePx[0] - truePx[0], p.centrePx[1] - truePx[1]),
            ];
            for (const bucket of d < 1 ? [close] : tiltDeg >= 20 ? [mid, tilted] : [mid]) {
              for (let k = 0; k < 3; k++) bucket[k] = Math.max(bucket[k], err[k]);
            }
          }
        }
      }
      expect(close[0]).toBeLessThan(1.5e-3);
      expect(close[2]).toBeLessThan(0.6);
      expect(mid[0]).toBeLessThan(2.5e-4);
      expect(mid[1]).toBeLessThan(1.5 * deg); // tilt 0 is ill-conditioned for the normal
      expect(mid[2]).toBeLessThan(0.08);
      expect(tilted[1]).toBeLessThan(0.05 * deg);
      expect(tilted[2]).toBeLessThan(0.005);
    });
  }

  it('ignores distortion at our peril: the same ellipse without undistortion is centimetres off', () => {
    const cam = { ...cam720, k1: -0.3, k2: 0.1 };
    const centre: Vec3 = [0.5, 0.28, 1];
    const normal = tiltedNormal(centre, 30 * deg, 1);
    const outer = projectCircleFitted(cam, centre, normal, OUTER / 2);
    const good = ellipseToPose(cam, outer, OUTER);
    const naive = ellipseToPose(cam720, outer, OUTER);
    expect(norm3(sub3(good.position, centre))).toBeLessThan(2e-4);
    expect(norm3(sub3(naive.position, centre))).toBeGreaterThan(0.01);
  });
});

describe('ellipse fitted from dense samples', () => {
  it('zero distortion: fitted and analytic ellipses give the same pose to 1e-9', () => {
    const centre: Vec3 = [0.2, 0.1, 1.2];
    const normal = tiltedNormal(centre, 40 * deg, 2);
    const a = ellipseToPose(cam720, projectCircleExact(cam720, centre, normal, OUTER / 2), OUTER);
    const b = ellipseToPose(cam720, projectCircleFitted(cam720, centre, normal, OUTER / 2), OUTER);
    expect(norm3(sub3(a.position, b.position))).toBeLessThan(1e-9);
  });
});
