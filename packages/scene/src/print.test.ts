// Print and mounting helpers: measured on rendered frames of a fronto-parallel marker.
import { describe, expect, test } from 'vitest';
import { makeCamera } from './camera.ts';
import { renderPhoto } from './photo.ts';
import { cutOut, greyPrint, inkSpread, onRobotBody, touchingClutter, withGuideCircle } from './print.ts';
import type { ScenePlanar } from './types.ts';

const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
const cam = makeCamera(300, 300, { fx: 500, fy: 500 });
const C = 149.5,
  R = 50; // outer radius 50 px at z = 0.61 m
const m: ScenePlanar = { kind: 'roundel', position: [0, 0, (500 * 0.061) / R], R: I };
const render = (objects: ScenePlanar[]) => renderPhoto({ camera: cam, objects, background: 110, supersample: 4 }).luma;
/** Grey along the ray at angle 0 (to the right) at radius r px. */
const right = (luma: Uint8Array, r: number) => luma[Math.round(C) * 300 + Math.round(C + r)];

describe('print helpers', () => {
  test('inkSpread keeps the centre and moves both printed edges by the same distance', () => {
    const s = inkSpread(m, -0.1);
    const dOuter = (s.outerDiameterM! - 0.122) / 2,
      dInner = (0.05 - s.innerDiameterM!) / 2;
    expect(dOuter).toBeCloseTo(dInner, 12);
    expect(s.innerDiameterM! / s.outerDiameterM!).toBeCloseTo((0.05 / 0.122) * 0.9, 12);
    expect(s.position).toEqual(m.position);
    expect(() => inkSpread(m, 0.5)).toThrow(/ratioChange/);
    expect(() => inkSpread({ ...m, kind: 'ring' }, 0.1)).toThrow(/roundel/);
  });
  test('cutOut: the background shows right outside the ring; a thin margin keeps a paper band', () => {
    const cut = render([cutOut(m, 1)]);
    expect(right(cut, R + 2)).toBe(110);
    expect(right(cut, R - 3)).toBe(25);
    const thin = render([cutOut(m, 1.1)]);
    expect(right(thin, R + 2)).toBe(230);
    expect(right(thin, R * 1.1 + 2)).toBe(110);
  });
  test('onRobotBody: the body grey touches the ring outside it, and the marker is still whole and visible', () => {
    const [body, mk] = onRobotBody(m, { grey: 140, sizeFactor: 2 });
    const frame = renderPhoto({ camera: cam, objects: [body, mk], background: 110, supersample: 4 });
    expect(right(frame.luma, R + 2)).toBe(140);
    expect(right(frame.luma, 2 * R + 3)).toBe(110);
    expect(frame.truth[0].visible).toBe(true);
  });
  test('withGuideCircle: a thin dark circle at 1.2 R on paper, and paper between it and the ring', () => {
    const luma = render(withGuideCircle(m, 1.2, 0.02));
    expect(right(luma, 1.2 * R)).toBeLessThan(60);
    expect(right(luma, 1.1 * R)).toBe(230);
    expect(right(luma, 1.3 * R)).toBe(230);
  });
  test('touchingClutter: the clutter starts within 1 px of the ring on its side only; the marker stays visible', () => {
    const objects = touchingClutter(m, { grey: 60, angleRad: 0 });
    const frame = renderPhoto({ camera: cam, objects, background: 110, supersample: 4 });
    expect(right(frame.luma, R + 1)).toBeLessThanOrEqual(60 + 5);
    expect(frame.luma[Math.round(C) * 300 + Math.round(C - R - 2)]).toBe(230); // the other side: paper
    expect(frame.truth[0].visible).toBe(true);
  });
  test('greyPrint sets the ink and paper greys, and refuses ink brighter than paper', () => {
    const luma = render([greyPrint(m, 60, 140)]);
    expect(right(luma, 0)).toBe(140);
    expect(right(luma, R * 0.7)).toBe(60);
    expect(() => greyPrint(m, 150, 90)).toThrow(/ink < paper/);
  });
});
