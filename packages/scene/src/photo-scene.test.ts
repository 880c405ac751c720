import { describe, expect, test } from 'vitest';
import { makeCamera } from './camera.ts';
import { ALL_CONDITIONS, COMBINED_CONDITIONS, photoScene } from './photo-scene.ts';

const small = makeCamera(320, 240, { hfovDeg: 60 });

describe('photoScene', () => {
  test('deterministic for a seed; one to three known conditions; the truth is the frame truth', () => {
    const a = photoScene(11, { camera: small }),
      b = photoScene(11, { camera: small });
    expect(Buffer.compare(Buffer.from(a.frame.luma), Buffer.from(b.frame.luma))).toBe(0);
    expect(a.conditions).toEqual(b.conditions);
    expect(a.conditions.length).toBeGreaterThanOrEqual(1);
    expect(a.conditions.length).toBeLessThanOrEqual(3);
    for (const c of a.conditions) expect(ALL_CONDITIONS).toContain(c);
    expect(a.truth).toBe(a.frame.truth);
    expect(a.truth.length).toBeGreaterThan(0);
  });
  test('conditions drawn over 40 seeds respect the exclusive groups and the pool', () => {
    const tinyCam = makeCamera(64, 48, { hfovDeg: 60 });
    for (let s = 0; s < 40; s++) {
      const p = photoScene(s, { camera: tinyCam, markers: 0, distractors: 0, pool: COMBINED_CONDITIONS });
      for (const c of p.conditions) expect(COMBINED_CONDITIONS).toContain(c);
      expect(p.conditions.includes('jpeg') && p.conditions.includes('jpeg420')).toBe(false);
      expect(new Set(p.conditions).size).toBe(p.conditions.length);
    }
  });
  test('forced conditions are applied: tiny markers are 4–7 px, guide circles and cut-outs add their objects', () => {
    const tiny = photoScene(3, { camera: small, conditions: ['tiny'] });
    expect(tiny.conditions).toEqual(['tiny']);
    for (const t of tiny.truth) {
      expect(t.outerRadiusPx).toBeGreaterThan(3.5);
      expect(t.outerRadiusPx).toBeLessThan(7.5);
    }
    const guide = photoScene(3, { camera: small, conditions: ['guideCircle'], markers: 1, distractors: 0 });
    expect(guide.options.objects.filter((o) => o.kind === 'ring').length).toBe(1);
    const body = photoScene(3, { camera: small, conditions: ['robotBody', 'jpeg420'], markers: 1, distractors: 0 });
    expect(body.options.objects[0].kind === 'disc' || body.options.objects[0].kind === 'paper').toBe(true);
    expect(body.options.objects[1].paperM).toBe(0);
    expect(body.frame.rgb?.length).toBe(3);
    expect(Object.keys(body.options.colours ?? {})).toContain('0');
  });
  test('bad options name the field', () => {
    expect(() => photoScene(1, { conditions: ['nope' as never] })).toThrow(/unknown condition "nope"/);
    expect(() => photoScene(1, { maxConditions: 0 })).toThrow(/maxConditions/);
    expect(() => photoScene(1, { markers: -1 })).toThrow(/markers/);
    expect(() => photoScene(1, { radiusPx: [1, 3] })).toThrow(/radiusPx/);
  });
});
