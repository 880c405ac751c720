import { describe, expect, it } from 'vitest';
import { canonicalRotation, makeCamera, prepareObject, renderScene, rotationFromTiltYaw, type ScenePlanar } from './index.ts';

const camera = makeCamera(320, 240, { hfovDeg: 60 });
const angleDiff = (a: number, b: number): number => Math.abs(((a - b + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);

describe('coded roundel', () => {
  it('pattern: 2n Manchester segments in the band [0.44, 0.56] of the ring width; bit 1 = (black, white)', () => {
    const value = 0b10110010,
      ink = 25,
      paper = 230;
    const o = prepareObject({ kind: 'roundel', position: [0, 0, 1], R: rotationFromTiltYaw(0), code: { bits: 8, value } }, 0, ink, paper);
    const mid = 0.043,
      segA = Math.PI / 8;
    for (let m = 0; m < 16; m++) {
      const a = (m + 0.5) * segA,
        bit = (value >>> (m >> 1)) & 1;
      const white = m % 2 === 0 ? bit === 0 : bit === 1;
      expect(o.pattern(mid * Math.cos(a), mid * Math.sin(a))).toBe(white ? paper : ink);
      for (const r of [0.025 + 0.43 * 0.036, 0.025 + 0.57 * 0.036, 0.03, 0.058])
        expect(o.pattern(r * Math.cos(a), r * Math.sin(a))).toBe(ink);
      expect(o.pattern(0.02 * Math.cos(a), 0.02 * Math.sin(a))).toBe(paper);
    }
    // phase rotates the code
    const p = prepareObject(
      { kind: 'roundel', position: [0, 0, 1], R: rotationFromTiltYaw(0), code: { bits: 8, value, phaseRad: segA } },
      0,
      ink,
      paper,
    );
    for (let m = 0; m < 16; m++) {
      const a = (m + 0.5) * segA;
      expect(p.pattern(mid * Math.cos(a + segA), mid * Math.sin(a + segA))).toBe(o.pattern(mid * Math.cos(a), mid * Math.sin(a)));
    }
  });

  it('without a code the roundel renders exactly as before; with one, only the band changes', () => {
    const base: ScenePlanar = { kind: 'roundel', position: [0.01, 0, 0.6], R: rotationFromTiltYaw(0.5, 0.3, 0.2) };
    const a = renderScene({ camera, objects: [base], supersample: 2 });
    const b = renderScene({ camera, objects: [{ ...base, code: undefined }], supersample: 2 });
    expect(Buffer.from(b.luma).equals(Buffer.from(a.luma))).toBe(true);
    expect(a.truth[0].id).toBeUndefined();
    expect('yawRad' in a.truth[0]).toBe(false);
    const c = renderScene({ camera, objects: [{ ...base, code: { bits: 8, value: 7 } }], supersample: 2 });
    let changed = 0;
    for (let i = 0; i < a.luma.length; i++) if (a.luma[i] !== c.luma[i]) changed++;
    expect(changed).toBeGreaterThan(50);
    const {
      truth: [t],
    } = c;
    // changed pixels lie near the band: outside ~ (0.6..1.0) of the truth outer ellipse they are identical
    for (let v = 0; v < 240; v++)
      for (let u = 0; u < 320; u++) {
        const i = v * 320 + u;
        if (a.luma[i] === c.luma[i]) continue;
        const e = t.outerEllipsePx,
          du = u - e.cx,
          dv = v - e.cy,
          ca = Math.cos(e.angle),
          sa = Math.sin(e.angle);
        const q = Math.hypot((ca * du + sa * dv) / e.a, (-sa * du + ca * dv) / e.b);
        expect(q).toBeGreaterThan(0.58);
        expect(q).toBeLessThan(0.86);
      }
  });

  it('truth: id, canonical code, yaw of the canonical zero phase in the plane and in the image', () => {
    const canon = 0b00001011; // canonical
    const rotated = ((canon << 3) | (canon >>> 5)) & 255; // canonical bit 0 now at value bit 3
    expect(canonicalRotation(rotated, 8)).toEqual({ canonical: canon, rotation: 3 });
    const f = renderScene({
      camera,
      supersample: 1,
      objects: [
        { kind: 'roundel', position: [-0.12, 0, 0.9], R: rotationFromTiltYaw(0), code: { bits: 8, value: canon, id: 4 } },
        { kind: 'roundel', position: [0.12, 0, 0.9], R: rotationFromTiltYaw(0), code: { bits: 8, value: rotated, phaseRad: 0.1 } },
        { kind: 'roundel', position: [0, 0.1, 1.2], R: rotationFromTiltYaw(0.6, 1, 0.8), code: { bits: 8, value: canon } },
      ],
    });
    const [a, b, c] = f.truth;
    expect(a.id).toBe(4);
    expect(b.id).toBeNull();
    expect(a.codeValue).toBe(canon);
    expect(b.codeValue).toBe(canon);
    expect(a.yawRad).toBeCloseTo(0, 12);
    expect(a.zeroPhaseDirCam![0]).toBeCloseTo(1, 12);
    expect(a.imageYawRad).toBeCloseTo(0, 3);
    expect(angleDiff(b.yawRad!, 0.1 + (3 * Math.PI) / 4)).toBeLessThan(1e-9);
    expect(angleDiff(b.imageYawRad!, b.yawRad!)).toBeLessThan(0.02); // facing the camera: plane angle ≈ image angle
    expect(angleDiff(c.yawRad!, 0.8)).toBeLessThan(0.6); // spin, seen through a tilt
    const z = c.zeroPhasePx!;
    expect(Math.hypot(z[0] - c.centrePx[0], z[1] - c.centrePx[1])).toBeLessThan(c.outerRadiusPx);
  });

  it('bad codes throw errors naming the field', () => {
    const mk = (code: object) => () =>
      prepareObject({ kind: 'roundel', position: [0, 0, 1], R: rotationFromTiltYaw(0), code } as ScenePlanar, 2, 25, 230);
    expect(mk({ bits: 2, value: 1 })).toThrow(/objects\[2\]\.code\.bits: expected an integer in 3\.\.16/);
    expect(mk({ bits: 8, value: 256 })).toThrow(/objects\[2\]\.code\.value: expected an integer in 0\.\.255/);
    expect(mk({ bits: 8, value: 3, bandInnerM: 0.05, bandOuterM: 0.04 })).toThrow(/code\.bandInnerM\/bandOuterM/);
    expect(mk({ bits: 8, value: 3, phaseRad: NaN })).toThrow(/code\.phaseRad/);
  });
});
