import { describe, expect, it } from 'vitest';
import { CameraBudget } from './camera-budget.ts';

describe('CameraBudget', () => {
  it('throttles a camera over its ms per second for the rest of that second, tells once, and lets it go next second', () => {
    const b = new CameraBudget(100);
    expect(b.spend(0, 60)).toBe(false);
    expect(b.throttled(100)).toBe(false);
    expect(b.spend(200, 60)).toBe(true);
    expect(b.shouldTell(200)).toBe(true);
    expect(b.shouldTell(300)).toBe(false);
    expect(b.throttled(500)).toBe(true);
    expect(b.throttled(999)).toBe(true);
    expect(b.droppedFrames).toBe(2);
    expect(b.throttled(1000)).toBe(false);
    expect(b.spend(1000, 10)).toBe(false);
    expect(b.throttledWindows).toBe(1);
  });
});
