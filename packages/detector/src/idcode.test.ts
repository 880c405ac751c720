import { describe, expect, it } from 'vitest';
import { canonicalRotation } from '@roundel/scene';
import { idCodes } from '@roundel/sheets';
import {
  canonicalCode,
  codeBand,
  codeOfId,
  codePeriod,
  lookupCode,
  makeIdSet,
  manchesterSymbols,
  rotateCode,
  rotationalDistance,
  selfDistance,
} from './idcode.ts';

describe('necklace codes', () => {
  it('rotates, finds periods and canonical forms', () => {
    expect(rotateCode(0b00000001, 1, 8)).toBe(0b10000000);
    expect(rotateCode(0b00000110, 1, 8)).toBe(0b00000011);
    expect(rotateCode(0b10110000, 4, 8)).toBe(0b00001011);
    expect(codePeriod(0b01010101, 8)).toBe(2);
    expect(codePeriod(0b00110011, 8)).toBe(4);
    expect(codePeriod(0b00000111, 8)).toBe(8);
    for (let v = 0; v < 256; v++) {
      const { canonical, rotation } = canonicalCode(v, 8);
      expect(rotateCode(v, rotation, 8)).toBe(canonical);
      for (let r = 0; r < 8; r++) expect(canonicalCode(rotateCode(v, r, 8), 8).canonical).toBe(canonical);
      expect(canonicalRotation(v, 8)).toEqual({ canonical, rotation }); // the scene's copy agrees
    }
  });

  it('Manchester: every bit has exactly one mid-bit transition', () => {
    const s = manchesterSymbols(0b10110010, 8);
    expect(s.length).toBe(16);
    for (let k = 0; k < 8; k++) expect(s[2 * k] + s[2 * k + 1]).toBe(1);
    expect(s[0]).toBe(0); // bit 0 = 0 → (white, black)
    expect(s[2]).toBe(1); // bit 1 = 1 → (black, white)
  });

  it('8 bits: 30 IDs at Hamming distance 1, 16 at 2, 2 at 3; all rotations of distinct IDs that far apart', () => {
    const counts: Record<number, number> = {};
    for (const d of [1, 2, 3]) {
      const set = makeIdSet(8, d);
      counts[d] = set.codes.length;
      set.codes.forEach((c, i) => {
        expect(canonicalCode(c, 8).canonical).toBe(c);
        expect(codePeriod(c, 8)).toBe(8);
        expect(selfDistance(c, 8)).toBeGreaterThanOrEqual(d);
        for (let j = 0; j < i; j++) expect(rotationalDistance(c, set.codes[j], 8)).toBeGreaterThanOrEqual(d);
      });
      // IDs numbered by canonical order
      expect([...set.codes].sort((a, b) => a - b)).toEqual(set.codes);
    }
    expect(counts).toEqual({ 1: 30, 2: 16, 3: 2 });
    for (const d of [1, 2, 3]) expect(idCodes(8, d)).toEqual(makeIdSet(8, d).codes); // the sheets' copy prints the same set
    expect(idCodes(10, 2)).toEqual(makeIdSet(10, 2).codes);
    expect(makeIdSet(10, 1).codes.length).toBe(99);
    expect(makeIdSet(12, 2).codes.length).toBe(170);
  });

  it('looks up every rotation of every ID, and rejects codes outside the set', () => {
    const set = makeIdSet(8, 1);
    set.codes.forEach((c, id) => {
      for (let r = 0; r < 8; r++) {
        const read = rotateCode(c, r, 8);
        const hit = lookupCode(set, read)!;
        expect(hit.id).toBe(id);
        expect(rotateCode(read, hit.rotation, 8)).toBe(c);
      }
      expect(codeOfId(set, id)).toBe(c);
    });
    expect(lookupCode(set, 0b01010101)).toBeNull(); // periodic
    expect(lookupCode(set, 0)).toBeNull();
    expect(() => codeOfId(set, 30)).toThrow(/id: expected an integer in 0\.\.29/);
    expect(() => makeIdSet(2)).toThrow(/bits: expected an integer in 3\.\.16/);
    expect(() => makeIdSet(8, 0)).toThrow(/minHamming/);
  });

  it('band sits in the middle of the black ring', () => {
    const b = codeBand(0.05, 0.122);
    expect(b.bandInnerM).toBeCloseTo(0.025 + 0.44 * 0.036, 12);
    expect(b.bandOuterM).toBeCloseTo(0.025 + 0.56 * 0.036, 12);
    expect(b.midM).toBeCloseTo(0.043, 12);
  });
});
