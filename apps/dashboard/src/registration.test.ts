import type { RegistrationMessage } from '@roundel/protocol';
import { describe, expect, it } from 'vitest';
import { DEFAULT_NEEDED, guidance, neededOf, offsetFromTape, OVERLAP_COLOURS, overlapColour, overlapFraction } from './registration.ts';

const POSE = { R: [1, 0, 0, 0, -1, 0, 0, 0, -1], t: [0, 0, 2] as [number, number, number] };
type Ov = RegistrationMessage['overlaps'][number];
const ov = (a: string, b: string, o: Partial<Ov> = {}): Ov => ({
  a,
  b,
  pairs: 0,
  inliers: 0,
  spreadM: 0,
  residualRmsM: null,
  yawStdDeg: null,
  ready: false,
  reason: '0 of 40 pairs',
  ...o,
});
const cam = (slot: string, registered: boolean) => ({
  slot,
  registered,
  deltaYawDeg: 0,
  deltaM: [0, 0] as [number, number],
  residualRmsM: registered ? 0.001 : null,
  pairs: 0,
  worldFromCamera: POSE,
});
const msg = (overlaps: Ov[], registered: string[], o: Partial<RegistrationMessage> = {}): RegistrationMessage => ({
  type: 'registration',
  timeMs: 1,
  state: 'collecting',
  originSlot: 'r0c0',
  ready: false,
  outliers: 0,
  overlaps,
  cameras: ['r0c0', 'r0c1', 'r0c2'].map((s) => cam(s, registered.includes(s))),
  ...o,
});

describe('registration guidance', () => {
  it('sends the user to the first overlap out from the registered cameras, with what it still needs', () => {
    const m = msg([ov('r0c0', 'r0c1', { pairs: 12, spreadM: 0.03, reason: '12 of 40 pairs' }), ov('r0c1', 'r0c2')], ['r0c0']);
    expect(guidance(m, DEFAULT_NEEDED)).toEqual({
      text: 'Move the marker through the overlap between r0c0 and r0c1: 12 of 40 simultaneous views so far.',
      overlap: 'r0c0|r0c1',
    });
    const next = msg(
      [ov('r0c0', 'r0c1', { pairs: 50, spreadM: 0.2, ready: true, reason: '' }), ov('r0c1', 'r0c2', { pairs: 45, spreadM: 0.01 })],
      ['r0c0', 'r0c1'],
    );
    const g = guidance(next, DEFAULT_NEEDED);
    expect(g.overlap).toBe('r0c1|r0c2');
    expect(g.text).toBe('Move the marker across the overlap between r0c1 and r0c2, not in one spot: spread 10 mm of 50 mm needed.');
  });

  it('once every camera is registered it asks for Accept; accepted and cancelled say what happened', () => {
    const done = msg([ov('r0c0', 'r0c1', { ready: true, reason: '' })], ['r0c0', 'r0c1', 'r0c2'], { ready: true });
    expect(guidance(done, DEFAULT_NEEDED).text).toMatch(/^Every camera is registered \(largest residual 1\.0 mm\).*press Accept/);
    expect(guidance({ ...done, state: 'accepted' }, DEFAULT_NEEDED).text).toMatch(/^Accepted/);
    expect(guidance({ ...done, state: 'cancelled' }, DEFAULT_NEEDED).text).toMatch(/without changing any camera pose/);
  });

  it("reads the thresholds from the hub's reasons when this page did not start the run", () => {
    const m = msg(
      [
        ov('r0c0', 'r0c1', { reason: '3 of 60 pairs' }),
        ov('r0c1', 'r0c2', { pairs: 70, reason: 'points too close together (spread 2.0 mm < 80 mm): move the marker across the overlap' }),
      ],
      ['r0c0'],
    );
    expect(neededOf(m, null)).toEqual({ pairs: 60, spreadM: 0.08 });
    expect(neededOf(m, { pairs: 10, spreadM: 0.01 })).toEqual({ pairs: 10, spreadM: 0.01 });
  });

  it('colours an overlap red → amber with the lesser of views and spread, green when ready', () => {
    expect(overlapColour(ov('a', 'b'), DEFAULT_NEEDED)).toBe(OVERLAP_COLOURS.empty);
    expect(overlapFraction(ov('a', 'b', { pairs: 20, spreadM: 0.05 }), DEFAULT_NEEDED)).toBeCloseTo(0.5, 9);
    expect(overlapFraction(ov('a', 'b', { pairs: 400, spreadM: 0.01 }), DEFAULT_NEEDED)).toBeCloseTo(0.2, 9);
    expect(overlapFraction(ov('a', 'b', { pairs: 400, spreadM: 1 }), DEFAULT_NEEDED)).toBeLessThan(1); // not ready yet (e.g. residual)
    expect(overlapColour(ov('a', 'b', { ready: true }), DEFAULT_NEEDED)).toBe(OVERLAP_COLOURS.ready);
  });
});

describe('offsetFromTape', () => {
  const down = (yawDeg: number, x: number, y: number) => {
    const a = (yawDeg * Math.PI) / 180,
      c = Math.cos(a),
      s = Math.sin(a);
    return { R: [c, s, 0, s, -c, 0, 0, 0, -1], t: [x, y, 2] as [number, number, number] };
  };

  it('is the proposed pose minus the tape grid pose, in the grid frame', () => {
    const o = offsetFromTape(down(1.2, 2.24, -0.03), [2.2, 0]);
    expect(o.dxM).toBeCloseTo(0.04, 9);
    expect(o.dyM).toBeCloseTo(-0.03, 9);
    expect(o.dyawDeg).toBeCloseTo(1.2, 9);
  });

  it('undoes a world frame rotated and moved away from the origin camera', () => {
    const tr = { theta: Math.PI / 2, tx: 1, ty: 2 };
    // tape slot at grid (2.2, 0) → world (1, 4.2), camera yaw 90° + 0.5°; true offset (0.01, 0.02) in the grid frame → world (−0.02, 0.01)
    const o = offsetFromTape(down(90.5, 1 - 0.02, 4.2 + 0.01), [2.2, 0], tr);
    expect(o.dxM).toBeCloseTo(0.01, 9);
    expect(o.dyM).toBeCloseTo(0.02, 9);
    expect(o.dyawDeg).toBeCloseTo(0.5, 9);
  });
});
