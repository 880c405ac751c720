import { describe, expect, it } from 'vitest';
import type { Ellipse, Vec2 } from './types.ts';
import { conicToEllipse, ellipseToConic, fitConic, fitEllipse, sampleEllipse } from './conic.ts';

const e: Ellipse = { cx: 812.25, cy: 401.75, a: 37.5, b: 21.25, angle: 0.6 };

function expectEllipse(got: Ellipse, want: Ellipse, tol: number): void {
  expect(Math.abs(got.cx - want.cx)).toBeLessThan(tol);
  expect(Math.abs(got.cy - want.cy)).toBeLessThan(tol);
  expect(Math.abs(got.a - want.a)).toBeLessThan(tol);
  expect(Math.abs(got.b - want.b)).toBeLessThan(tol);
  expect(Math.abs(got.angle - want.angle)).toBeLessThan(tol);
}

describe('conics', () => {
  it('ellipse → conic → ellipse round trip, angle normalised to (−π/2, π/2]', () => {
    expectEllipse(conicToEllipse(ellipseToConic(e)), e, 1e-9);
    const back = conicToEllipse(ellipseToConic({ ...e, angle: 0.6 + Math.PI }));
    expect(back.angle).toBeCloseTo(0.6, 9);
    const swapped = conicToEllipse(ellipseToConic({ ...e, a: 21.25, b: 37.5, angle: 0.6 - Math.PI / 2 }));
    expectEllipse(swapped, e, 1e-9);
  });

  it('sampled points lie on the conic', () => {
    const Q = ellipseToConic(e);
    for (const [x, y] of sampleEllipse(e, 16)) {
      const val = Q[0] * x * x + 2 * Q[1] * x * y + Q[4] * y * y + 2 * Q[2] * x + 2 * Q[5] * y + Q[8];
      expect(Math.abs(val)).toBeLessThan(1e-9);
    }
  });

  it('fitEllipse recovers an exact ellipse from 6 and from 64 points (far from the origin)', () => {
    expectEllipse(fitEllipse(sampleEllipse(e, 6)), e, 1e-8);
    expectEllipse(fitEllipse(sampleEllipse(e, 64)), e, 1e-8);
    const far = { ...e, cx: 1e5, cy: -3e4, a: 5, b: 4.9 };
    expectEllipse(fitEllipse(sampleEllipse(far, 32)), far, 1e-6);
  });

  it('fitEllipse on noisy points stays within 0.05 px', () => {
    let seed = 7;
    const rnd = () => (seed = (seed * 16807) % 2147483647) / 2147483647 - 0.5;
    const pts: Vec2[] = sampleEllipse(e, 400).map(([x, y]) => [x + 0.1 * rnd(), y + 0.1 * rnd()]);
    expectEllipse(fitEllipse(pts), { ...e }, 0.05);
  });

  it('rejects too few points and non-ellipses', () => {
    expect(() =>
      fitConic([
        [0, 0],
        [1, 1],
        [2, 2],
        [3, 3],
      ]),
    ).toThrow(/at least 5 points/);
    expect(() => conicToEllipse([1, 0, 0, 0, -1, 0, 0, 0, -1])).toThrow(/not an ellipse/);
  });
});
