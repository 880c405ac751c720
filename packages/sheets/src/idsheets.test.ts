import { describe, expect, it } from 'vitest';
import { codeSectors, idCodes, idMarkerSheet, pagesToPDF, pageToSVG, type Shape } from './index.ts';

type Sector = Extract<Shape, { kind: 'sector' }>;

describe('ID marker sheets', () => {
  it('ID sets: 30 IDs at 8 bits / Hamming 1, 16 at Hamming 2', () => {
    expect(idCodes(8, 1).length).toBe(30);
    expect(idCodes(8, 2).length).toBe(16);
    expect(idCodes(8, 1).slice(0, 4)).toEqual([1, 3, 5, 7]);
    expect(() => idCodes(20)).toThrow(/bits: expected an integer in 3\.\.16/);
  });

  it('code sectors are exactly the white Manchester segments: bit 1 = (black, white), bit 0 = (white, black)', () => {
    for (const value of idCodes(8, 1)) {
      const sectors = codeSectors(value, 8, 0, 0, 40, 45) as Sector[];
      let total = 0;
      for (const s of sectors) {
        expect(s.a1).toBeGreaterThan(s.a0);
        total += s.a1 - s.a0;
      }
      expect(total).toBeCloseTo(Math.PI, 12); // half the segments are white
      for (let m = 0; m < 16; m++) {
        const a = ((m + 0.5) * Math.PI) / 8;
        const inside = sectors.some((s) => [a, a + 2 * Math.PI].some((x) => x > s.a0 && x < s.a1));
        const bit = (value >>> (m >> 1)) & 1;
        expect(inside).toBe(m % 2 === 0 ? bit === 0 : bit === 1);
      }
    }
  });

  it('prints every ID of the set, each labelled, as SVG and PDF', () => {
    const pages = idMarkerSheet({ bits: 8, minHamming: 1 });
    const svgs = pages.map(pageToSVG);
    const all = svgs.join('\n');
    for (let id = 0; id < 30; id++) expect(all).toContain(`>ID ${id}</text>`);
    expect(all).toContain('Roundel ID markers (8 bits, Hamming 1)');
    expect((all.match(/<path /g) ?? []).length).toBe(pages.flatMap((p) => p.shapes).filter((s) => s.kind === 'sector').length);
    const pdf = pagesToPDF(pages, 'Roundel ID markers');
    const text = Array.from(pdf, (b) => String.fromCharCode(b)).join('');
    expect(text.startsWith('%PDF-1.4')).toBe(true);
    expect(text).toContain('(ID 29) Tj');
    expect((text.match(/\/Type \/Page /g) ?? []).length).toBe(pages.length);
    // a chosen subset, Hamming 2
    const two = idMarkerSheet({ bits: 8, minHamming: 2, ids: [0, 15], outerDiameterM: 0.061, innerDiameterM: 0.025 });
    expect(two.length).toBe(1);
    expect(two[0].shapes.filter((s) => s.kind === 'text' && /^ID \d+$/.test(s.text)).map((s) => (s as { text: string }).text)).toEqual([
      'ID 0',
      'ID 15',
    ]);
    expect(() => idMarkerSheet({ minHamming: 2, ids: [16] })).toThrow(/ids: expected integers in 0\.\.15/);
  });
});
