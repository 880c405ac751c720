import { describe, expect, it } from 'vitest';
import { ERROR_CODES } from './error-codes.ts';
import { FATAL_HELLO_ERRORS, FATAL_SESSION_ERRORS, isFatalError } from './fatal-codes.ts';

describe('fatal error codes', () => {
  it('a refused hello stops every role; a camera also stops for an unprovable device or a slot not in the grid', () => {
    for (const role of ['camera', 'dashboard', 'robot'] as const) {
      for (const code of ['badToken', 'clientTooOld', 'serverTooOld', 'notAuthenticated', 'forbidden'] as const)
        expect(isFatalError(role, code, false)).toBe(true);
      expect(isFatalError(role, 'rateLimited', false)).toBe(false);
    }
    expect(isFatalError('camera', 'badDeviceSecret', false)).toBe(true);
    expect(isFatalError('camera', 'unknownSlot', false)).toBe(true);
    expect(isFatalError('robot', 'unknownSlot', false)).toBe(false);
    expect(isFatalError('camera', 'slotTaken', false)).toBe(false);
  });

  it('after welcome only a revoked token or a version mismatch ends the session; a forbidden request does not', () => {
    expect(isFatalError('robot', 'badToken', true)).toBe(true);
    expect(isFatalError('robot', 'forbidden', true)).toBe(false);
    expect(isFatalError('camera', 'unknownSlot', true)).toBe(false);
  });

  it('every listed code is a protocol error code', () => {
    for (const code of [...Object.values(FATAL_HELLO_ERRORS).flat(), ...FATAL_SESSION_ERRORS]) expect(ERROR_CODES).toContain(code);
  });
});
