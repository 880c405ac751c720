// Roundel marker identities: n-bit necklace codes, Manchester coded in a band in the middle of the black ring
// (layout: README-ids.md). Written from the published description of WhyCode (Lightbody, Krajník et al., SAC 2017).
// Pure TypeScript: no DOM, no Node.

/** Bit k of a code value (LSB = bit 0) sits at plane angles [k, k+1)·2π/n, counter-clockwise from the plane's x axis toward its y axis. */
export const DEFAULT_CODE_BITS = 8;
/** Largest supported bit count (the greedy selection is O(4^n) at worst). */
export const MAX_CODE_BITS = 16;

/** Code band, as fractions of the ring width w = rOuter − rInner, measured from the inner edge: white segments in [0.44, 0.56]·w. */
export const BAND_INNER_FRACTION = 0.44;
export const BAND_OUTER_FRACTION = 0.56;

function checkBits(bits: number): void {
  if (!Number.isInteger(bits) || bits < 3 || bits > MAX_CODE_BITS)
    throw new Error(`bits: expected an integer in 3..${MAX_CODE_BITS}, got ${bits}`);
}

/** Radii (m) of the code band of a marker: the white Manchester segments lie between bandInnerM and bandOuterM. */
export function codeBand(innerDiameterM = 0.05, outerDiameterM = 0.122): { bandInnerM: number; bandOuterM: number; midM: number } {
  const ri = innerDiameterM / 2,
    ro = outerDiameterM / 2,
    w = ro - ri;
  return { bandInnerM: ri + BAND_INNER_FRACTION * w, bandOuterM: ri + BAND_OUTER_FRACTION * w, midM: ri + 0.5 * w };
}

/** Rotates an n-bit value so that bit r becomes bit 0: result bit j = value bit (j + r) mod n. */
export function rotateCode(value: number, r: number, bits: number): number {
  const mask = (1 << bits) - 1;
  r = ((r % bits) + bits) % bits;
  return r === 0 ? value & mask : ((value >>> r) | (value << (bits - r))) & mask;
}

export function popcount(x: number): number {
  let c = 0;
  while (x) {
    x &= x - 1;
    c++;
  }
  return c;
}

/** Smallest p > 0 with rotateCode(value, p) === value (n for an aperiodic code). */
export function codePeriod(value: number, bits: number): number {
  for (let p = 1; p < bits; p++) if (bits % p === 0 && rotateCode(value, p, bits) === value) return p;
  return bits;
}

/** Canonical form = minimal rotation; `rotation` r with rotateCode(value, r) === canonical (smallest such r). */
export function canonicalCode(value: number, bits: number): { canonical: number; rotation: number } {
  let best = Infinity,
    rot = 0;
  for (let r = 0; r < bits; r++) {
    const v = rotateCode(value, r, bits);
    if (v < best) {
      best = v;
      rot = r;
    }
  }
  return { canonical: best, rotation: rot };
}

/** Minimum Hamming distance between a and any rotation of b. */
export function rotationalDistance(a: number, b: number, bits: number): number {
  let d = bits;
  for (let r = 0; r < bits; r++) d = Math.min(d, popcount(a ^ rotateCode(b, r, bits)));
  return d;
}

/** Minimum Hamming distance between a code and its own non-trivial rotations (0 for a periodic code). */
export function selfDistance(value: number, bits: number): number {
  let d = bits;
  for (let r = 1; r < bits; r++) d = Math.min(d, popcount(value ^ rotateCode(value, r, bits)));
  return d;
}

/** Manchester symbols of a code, 2n entries, 1 = black ink: bit 1 → (black, white), bit 0 → (white, black). */
export function manchesterSymbols(value: number, bits: number): Uint8Array {
  const s = new Uint8Array(2 * bits);
  for (let k = 0; k < bits; k++) {
    const b = (value >>> k) & 1;
    s[2 * k] = b;
    s[2 * k + 1] = 1 - b;
  }
  return s;
}

export interface IdSet {
  bits: number;
  /** Minimum Hamming distance between every rotation of distinct codes, and between a code and its own rotations. */
  minHamming: number;
  /** Canonical code values; the index is the ID. */
  codes: number[];
  /** canonical code → ID */
  byCode: Map<number, number>;
}

const cache = new Map<string, IdSet>();

/**
 * Greedy ID set: canonical (minimal-rotation), aperiodic codes in ascending order, each kept if it is at least
 * `minHamming` bits from every rotation of every code kept so far and from its own rotations. IDs = order kept.
 * 8 bits: minHamming 1 → 30 IDs (all aperiodic necklaces), 2 → 16, 3 → 2; 10 bits: 99, 51, 5; 12 bits: 335, 170, 13.
 */
export function makeIdSet(bits = DEFAULT_CODE_BITS, minHamming = 1): IdSet {
  checkBits(bits);
  if (!Number.isInteger(minHamming) || minHamming < 1 || minHamming > bits)
    throw new Error(`minHamming: expected an integer in 1..${bits}, got ${minHamming}`);
  const key = `${bits}/${minHamming}`;
  const hit = cache.get(key);
  if (hit) return hit;
  const codes: number[] = [];
  for (let v = 0; v < 1 << bits; v++) {
    if (canonicalCode(v, bits).canonical !== v || codePeriod(v, bits) !== bits) continue;
    if (selfDistance(v, bits) < minHamming) continue;
    if (codes.every((c) => rotationalDistance(v, c, bits) >= minHamming)) codes.push(v);
  }
  const set: IdSet = { bits, minHamming, codes, byCode: new Map(codes.map((c, i) => [c, i])) };
  cache.set(key, set);
  return set;
}

/** The code value (canonical) of an ID; throws a clear error for an ID outside the set. */
export function codeOfId(set: IdSet, id: number): number {
  if (!Number.isInteger(id) || id < 0 || id >= set.codes.length)
    throw new Error(`id: expected an integer in 0..${set.codes.length - 1} (${set.bits} bits, Hamming ${set.minHamming}), got ${id}`);
  return set.codes[id];
}

/** Looks up a code read in any rotation: its ID and the rotation r (rotateCode(read, r) = canonical), or null if not in the set. */
export function lookupCode(set: IdSet, read: number): { id: number; canonical: number; rotation: number } | null {
  const { canonical, rotation } = canonicalCode(read, set.bits);
  const id = set.byCode.get(canonical);
  return id === undefined ? null : { id, canonical, rotation };
}
