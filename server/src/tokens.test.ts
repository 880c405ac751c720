import { describe, expect, it } from 'vitest';
import { RateLimiter } from './limits.ts';
import { joinToken, randomToken, tokenEquals, TOKEN_PATTERN } from './tokens.ts';

describe('tokens', () => {
  it('join tokens are HMACs of the slot: stable, different per slot and per secret, URL-safe', () => {
    const s = randomToken();
    expect(joinToken(s, 'r0c1')).toBe(joinToken(s, 'r0c1'));
    expect(joinToken(s, 'r0c1')).not.toBe(joinToken(s, 'r0c2'));
    expect(joinToken(randomToken(), 'r0c1')).not.toBe(joinToken(s, 'r0c1'));
    expect(joinToken(s, 'r0c1')).toMatch(/^[A-Za-z0-9_-]{22}$/);
    expect(randomToken()).toMatch(TOKEN_PATTERN);
  });

  it('tokenEquals compares exactly, and rejects other lengths and non-strings', () => {
    expect(tokenEquals('abc', 'abc')).toBe(true);
    expect(tokenEquals('abd', 'abc')).toBe(false);
    expect(tokenEquals('ab', 'abc')).toBe(false);
    expect(tokenEquals(undefined, 'abc')).toBe(false);
    expect(tokenEquals('', '')).toBe(false);
  });
});

describe('RateLimiter', () => {
  it('passes the burst, replies once per second while dropping, and closes after sustained abuse', () => {
    const l = new RateLimiter(10, 0, 50);
    const verdicts = Array.from({ length: 70 }, () => l.check(0));
    expect(verdicts.filter((v) => v === 'pass')).toHaveLength(10);
    expect(verdicts.filter((v) => v === 'reply')).toHaveLength(1);
    expect(verdicts[verdicts.length - 1]).toBe('close');
  });

  it('refills at the configured rate', () => {
    const l = new RateLimiter(10, 0);
    for (let i = 0; i < 10; i++) l.check(0);
    expect(l.check(0)).toBe('reply');
    expect(l.check(100)).toBe('pass');
    expect(l.check(100)).toBe('drop');
  });
});
