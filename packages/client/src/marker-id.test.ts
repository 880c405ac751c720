import { describe, expect, it } from 'vitest';
import { markerIdOf, markerTargetId } from './index.ts';

describe('marker target ids', () => {
  it('maps IDs to m<id> names and back, and rejects bad input', () => {
    expect(markerTargetId(0)).toBe('m0');
    expect(markerTargetId(29)).toBe('m29');
    expect(markerIdOf('m29')).toBe(29);
    expect(markerIdOf('t3')).toBeNull();
    expect(markerIdOf('m03')).toBeNull();
    expect(() => markerTargetId(-1)).toThrow('markerTargetId: id must be an integer in 0..1000000, got -1');
    expect(() => markerTargetId(1.5)).toThrow(/got 1.5/);
  });
});
