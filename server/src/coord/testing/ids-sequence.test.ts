// Issue 8 "Must show" on a shorter window (the full 3000 frames: `npx tsx server/src/coord/testing/ids-sequence.ts`):
// four coded robots turning and crossing with motion blur, through the real wasm detector and the hub's Coordinator.
import { describe, expect, it } from 'vitest';
import { runIdsSequence } from './ids-sequence.ts';

describe('four coded robots turning and crossing (rendered, motion blur) → detector → hub', () => {
  it('zero ID flips in the published tracks; every robot published under its own m<id> with a heading', async () => {
    // frames 2900-2999 hold the sequence's closest approach (0.28 m between marker centres)
    const r = await runIdsSequence({ frames: 100, startFrame: 2900 });
    console.log(`ids sequence (100 frames): ${JSON.stringify(r)}`);
    expect(r.minSeparationM).toBeLessThan(0.3);
    expect(r.detected / r.robotViews).toBeGreaterThan(0.95);
    expect(r.decodedWrong).toBe(0);
    expect(r.idFlips).toBe(0);
    expect(r.wrongIdPoses).toBe(0);
    expect(r.trackSwaps).toBe(0);
    expect(r.targetIds).toEqual(['m1', 'm12', 'm23', 'm7']);
    for (const c of Object.values(r.coverage)) expect(c).toBeGreaterThan(0.9);
    expect(r.yawErrMedianDeg).toBeLessThan(2);
  }, 120_000);
});
