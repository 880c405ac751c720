import { describe, expect, it } from 'vitest';
import { robotsSequence } from './index.ts';

const robots = [
  { id: 1, code: 0b00000111 },
  { id: 7, code: 0b00011011 },
  { id: 12, code: 0b00101011 },
  { id: 23, code: 0b01010111 },
];

describe('robotsSequence', () => {
  it('four robots stay in view, never closer than 0.25 m, head where they drive, and are drawn where the truth says', () => {
    const seq = robotsSequence({ robots });
    expect(seq.frames).toBe(3000);
    expect(seq.minSeparationM).toBeGreaterThan(0.25);
    expect(seq.minSeparationM).toBeLessThan(0.35); // they do come close (crossings)
    for (const f of [0, 777, 2999]) {
      for (const r of seq.truth(f)) {
        expect(r.centrePx[0]).toBeGreaterThan(40);
        expect(r.centrePx[0]).toBeLessThan(seq.camera.width - 40);
        expect(r.centrePx[1]).toBeGreaterThan(40);
        expect(r.centrePx[1]).toBeLessThan(seq.camera.height - 40);
        expect(Math.abs(Math.atan2(r.velocityMps[1], r.velocityMps[0]) - r.headingRad)).toBeLessThan(1e-9);
        expect(Math.hypot(r.velocityMps[0], r.velocityMps[1])).toBeGreaterThan(0.05);
      }
    }
    const frame = seq.render(777);
    for (const r of frame.robots) {
      // the white inner disc at the marker centre, the black ring 20 px out along +u
      const at = (du: number) => frame.luma[Math.round(r.centrePx[1]) * frame.width + Math.round(r.centrePx[0] + du)];
      expect(at(0)).toBeGreaterThan(180);
      expect(Math.min(at(14), at(16), at(18))).toBeLessThan(90);
    }
    expect(() => robotsSequence({ robots: [] })).toThrow('robotsSequence: robots must be an array of 1..4 { id, code }');
    expect(() => robotsSequence({ robots, exposureMs: -1 })).toThrow('robotsSequence: exposureMs must be a number in 0..1000, got -1');
    expect(() => seq.render(3000)).toThrow('robotsSequence.render: index must be an integer in 0..2999, got 3000');
  });
});
