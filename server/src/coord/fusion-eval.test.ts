// Fusion in overlaps: the published pose combines simultaneous views by predicted variance. Does it beat the best
// single camera? The same recorded camera messages (geometry noise model: errors grow off-centre) are replayed into a
// Coordinator that hears every camera and into ones that hear a single camera.
import { describe, expect, it } from 'vitest';
import { type SimMessage, SimWorld } from '../sim/index.ts';
import { Coordinator } from './coordinator.ts';
import { lineWandPoints, loopPath, percentile } from './registration-harness.ts';
import type { CoordinatorSettingsPatch } from './settings.ts';

const FPS = 30;

/** Overlap strips of a 1 × 3 line (default camera and spacing), shrunk by the marker's detection margin. */
const OVERLAPS = [
  { name: 'r0c0|r0c1', a: 'r0c0', b: 'r0c1', x0: 0.99, x1: 1.21 },
  { name: 'r0c1|r0c2', a: 'r0c1', b: 'r0c2', x0: 3.19, x1: 3.41 },
];

function record(seed: number): { world: SimWorld; msgs: SimMessage[] } {
  const { path, periodS } = loopPath(lineWandPoints(3), 0.5);
  const world = new SimWorld({ rows: 1, cols: 3, seed, targets: [{ path }], noiseModel: 'geometry', edgeNoisePx: 0.3 });
  const msgs: SimMessage[] = [];
  for (let f = 0; f < Math.ceil(periodS * FPS); f++) msgs.push(...world.step()); // every camera runs (commands ignored)
  return { world, msgs };
}

/** Replays the messages of `slots` only; returns the floor error of every pose published while the truth is in an overlap. */
function replay(world: SimWorld, msgs: SimMessage[], slots: string[], settings?: CoordinatorSettingsPatch) {
  const coord = new Coordinator({ grid: world.grid(), settings, now: () => 0 });
  for (const c of world.cameras) if (slots.includes(c.slotId)) coord.addCamera(c.slotId, c.model);
  const byOverlap = new Map<string, number[]>(OVERLAPS.map((o) => [o.name, []]));
  /** Only the poses that fused two views (each moment's pose after its second camera arrived). */
  const fusedOnly = new Map<string, number[]>(OVERLAPS.map((o) => [o.name, []]));
  let fusedMoments = 0;
  for (const m of msgs) {
    if (!slots.includes(m.slotId)) continue;
    const r =
      m.message.type === 'detections'
        ? coord.onDetections(m.slotId, m.message, m.receiveTimeMs)
        : coord.onStatus(m.slotId, m.message, m.receiveTimeMs);
    for (const p of r.poses) {
      const t = world.truth(p.timeMs ?? m.receiveTimeMs)[0]!;
      const ov = OVERLAPS.find((o) => t[0] >= o.x0 && t[0] <= o.x1);
      if (!ov) continue;
      const e = Math.hypot(p.position[0] - t[0], p.position[1] - t[1]);
      if (p.cameras.length > 1) {
        fusedMoments++;
        fusedOnly.get(ov.name)!.push(e);
      }
      byOverlap.get(ov.name)!.push(e);
    }
  }
  return { byOverlap, fusedOnly, fusedMoments };
}

const mm = (m: number) => (m * 1000).toFixed(2);

describe('fusion in overlaps vs the best single camera', () => {
  for (const [label, settings] of [
    ['Kalman filter (default accelNoise 2 m/s²)', undefined],
    ['filter nearly off (accelNoise 1000 m/s²: published ≈ measurement)', { fusion: { accelNoiseMps2: 1000 } }],
  ] as const) {
    it(`fused median error is below the best single camera's in every overlap — ${label}`, () => {
      const { world, msgs } = record(21);
      const all = replay(world, msgs, ['r0c0', 'r0c1', 'r0c2'], settings);
      expect(all.fusedMoments).toBeGreaterThan(200);
      const lines = [`fusion vs single cameras, ${label}, geometry noise (0.3 px per edge pixel):`];
      for (const o of OVERLAPS) {
        const fused = all.byOverlap.get(o.name)!;
        const a = replay(world, msgs, [o.a], settings).byOverlap.get(o.name)!;
        const b = replay(world, msgs, [o.b], settings).byOverlap.get(o.name)!;
        const med = { fused: percentile(fused, 50), a: percentile(a, 50), b: percentile(b, 50) };
        const best = Math.min(med.a, med.b);
        const two = all.fusedOnly.get(o.name)!;
        lines.push(
          `  ${o.name}: every published pose median ${mm(med.fused)} mm p99 ${mm(percentile(fused, 99))} mm (n=${fused.length}), the fused ones (2 views) ${mm(percentile(two, 50))} mm p99 ${mm(percentile(two, 99))} (n=${two.length}); ${o.a} alone ${mm(med.a)} mm p99 ${mm(percentile(a, 99))} (n=${a.length}); ${o.b} alone ${mm(med.b)} mm p99 ${mm(percentile(b, 99))} (n=${b.length}); fused/best = ${(med.fused / best).toFixed(2)}`,
        );
        expect(fused.length).toBeGreaterThan(100);
        expect(med.fused).toBeLessThan(best);
        expect(percentile(two, 50)).toBeLessThan(best);
      }
      console.log(lines.join('\n'));
    });
  }
});
