import { describe, expect, it } from 'vitest';
import { lagNote } from './lag-note.ts';

describe('lagNote', () => {
  it('says what was corrected, and where the lag comes from', () => {
    expect(lagNote({ ms: 67.4, stdMs: 0.5, source: 'registration', corrected: true })).toBe(
      ', corrected (solved with its registration): its capture times are moved back 67 ms',
    );
    expect(lagNote({ ms: 67, stdMs: 2, source: 'overlaps', corrected: true })).toBe(', corrected: its capture times are moved back 67 ms');
  });
  it('says why a lag is only shown, and nothing for one within noise', () => {
    expect(lagNote({ ms: 40, stdMs: 3, source: 'overlaps', corrected: false })).toMatch(
      /^, not corrected \(only once the camera is registered/,
    );
    expect(lagNote({ ms: 1, stdMs: 1, corrected: false })).toBe('');
  });
});
