// Printable ID markers: roundels with a Manchester-coded necklace code in the middle of the black ring
// (layout: packages/detector/README-ids.md). The ID set is the same greedy selection as the detector's idcode.ts.
import type { Page, Shape } from './page.ts';
import { defaultMarkerSheet, markerSheet, type MarkerSheetOptions } from './sheets.ts';

export interface IdMarkerSheetOptions extends MarkerSheetOptions {
  /** Code bits n (default 8): 2n Manchester segments around the ring. */
  bits: number;
  /** Minimum Hamming distance between all rotations of distinct codes (default 1: 30 IDs at 8 bits). */
  minHamming: number;
  /** IDs to print (default: every ID of the set, in order). */
  ids?: number[];
  /** Code band as fractions of the ring width from its inner edge (default 0.44..0.56, as the detector's decoder). */
  bandFractions: [number, number];
}

export const defaultIdMarkerSheet: IdMarkerSheetOptions = { ...defaultMarkerSheet, bits: 8, minHamming: 1, bandFractions: [0.44, 0.56] };

const popcount = (x: number): number => {
  let c = 0;
  while (x) {
    x &= x - 1;
    c++;
  }
  return c;
};
const rot = (v: number, r: number, n: number): number => (r === 0 ? v : ((v >>> r) | (v << (n - r))) & ((1 << n) - 1));

/**
 * Canonical code values of the ID set (index = ID): minimal-rotation aperiodic n-bit codes in ascending order, kept
 * greedily when ≥ minHamming bits from every rotation of the kept codes and of themselves. Mirrors the detector's makeIdSet.
 */
export function idCodes(bits = 8, minHamming = 1): number[] {
  if (!Number.isInteger(bits) || bits < 3 || bits > 16) throw new Error(`bits: expected an integer in 3..16, got ${bits}`);
  if (!Number.isInteger(minHamming) || minHamming < 1 || minHamming > bits)
    throw new Error(`minHamming: expected an integer in 1..${bits}, got ${minHamming}`);
  const codes: number[] = [];
  const dist = (a: number, b: number, self: boolean): number => {
    let d = bits;
    for (let r = self ? 1 : 0; r < bits; r++) d = Math.min(d, popcount(a ^ rot(b, r, bits)));
    return d;
  };
  for (let v = 0; v < 1 << bits; v++) {
    let canonical = true;
    for (let r = 1; r < bits && canonical; r++) if (rot(v, r, bits) <= v) canonical = false; // minimal and aperiodic
    if (!canonical || dist(v, v, true) < minHamming) continue;
    if (codes.every((c) => dist(v, c, false) >= minHamming)) codes.push(v);
  }
  return codes;
}

/** White sectors (runs of white Manchester segments) of a code: bit k → segments 2k, 2k+1 = (black, white) for 1, (white, black) for 0. */
export function codeSectors(value: number, bits: number, cx: number, cy: number, r0: number, r1: number): Shape[] {
  const segs = 2 * bits,
    da = (2 * Math.PI) / segs;
  const white = (m: number): boolean => {
    const k = (m % segs) >> 1,
      b = (value >>> k) & 1;
    return (m % 2 === 0) === (b === 0);
  };
  let start = 0;
  while (white(start)) start++; // start a run search at a black segment so runs never wrap
  const out: Shape[] = [];
  let m = start + 1;
  while (m < start + segs) {
    if (!white(m)) {
      m++;
      continue;
    }
    let e = m;
    while (e + 1 < start + segs && white(e + 1)) e++;
    out.push({ kind: 'sector', cx, cy, r0, r1, a0: m * da, a1: (e + 1) * da });
    m = e + 1;
  }
  return out;
}

/** Pages of ID markers, each labelled with its ID (bold, top-left of its square) and the code set, cut lines as markerSheet. */
export function idMarkerSheet(options: Partial<IdMarkerSheetOptions> = {}): Page[] {
  const o = { ...defaultIdMarkerSheet, ...options };
  const codes = idCodes(o.bits, o.minHamming);
  const ids = o.ids ?? codes.map((_, i) => i);
  if (!Array.isArray(ids) || ids.length < 1) throw new Error('ids: expected at least one ID');
  for (const id of ids)
    if (!Number.isInteger(id) || id < 0 || id >= codes.length)
      throw new Error(`ids: expected integers in 0..${codes.length - 1} (${o.bits} bits, Hamming ${o.minHamming}), got ${id}`);
  const [f0, f1] = o.bandFractions;
  if (!(f0 > 0 && f0 < f1 && f1 < 1)) throw new Error(`bandFractions: expected 0 < f0 < f1 < 1, got ${f0}, ${f1}`);
  const pages = markerSheet({ ...o, count: ids.length });
  const ri = (o.innerDiameterM * 1000) / 2,
    ro = (o.outerDiameterM * 1000) / 2,
    w = ro - ri,
    side = 2 * ro * o.paperFactor;
  const setLabel = `${o.bits} bits, Hamming ${o.minHamming}`;
  const retitle = (t: string): string => t.replace('Roundel markers', `Roundel ID markers (${setLabel})`).replace(' (actual size)', '');
  let next = 0;
  return pages.map((p) => {
    const shapes: Shape[] = [];
    let lastId = -1;
    for (const s of p.shapes) {
      if (s.kind === 'annulus') {
        lastId = ids[next++];
        shapes.push(s, ...codeSectors(codes[lastId], o.bits, s.cx, s.cy, ri + f0 * w, ri + f1 * w));
        const size = Math.min(6, side * 0.045);
        shapes.push({ kind: 'text', x: s.cx - side / 2 + size * 0.4, y: s.cy - side / 2 + size * 1.1, sizeMm: size, text: `ID ${lastId}` });
      } else if (s.kind === 'text' && lastId >= 0 && s.text.startsWith('outer ')) {
        shapes.push({ ...s, text: `ID ${lastId} (${setLabel}, code 0x${codes[lastId].toString(16)}) ${s.text}` });
      } else if (s.kind === 'text' && s.text.startsWith('Roundel markers')) {
        shapes.push({ ...s, text: retitle(s.text) });
      } else shapes.push(s);
    }
    return { ...p, title: retitle(p.title), shapes };
  });
}
