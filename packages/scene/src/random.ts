import { mulberry32 } from '@roundel/geometry';

/** Seeded PRNG (geometry's mulberry32) with the draws a scene needs: deterministic floats in [0, 1). */
export interface Rng {
  (): number;
  /** Uniform in [lo, hi). */
  uniform(lo: number, hi: number): number;
  /** Integer in [lo, hi] inclusive. */
  int(lo: number, hi: number): number;
  /** Standard normal (Box–Muller). */
  gauss(): number;
  pick<T>(items: readonly T[]): T;
}

export function createRng(seed = 1): Rng {
  const next = mulberry32((Math.floor(seed) ^ 0x9e3779b9) >>> 0);
  let spare = NaN;
  const rng = next as Rng;
  rng.uniform = (lo, hi) => lo + (hi - lo) * next();
  rng.int = (lo, hi) => lo + Math.floor(next() * (hi - lo + 1));
  rng.gauss = () => {
    if (!Number.isNaN(spare)) {
      const v = spare;
      spare = NaN;
      return v;
    }
    let u = 0;
    while (u <= 1e-300) u = next();
    const r = Math.sqrt(-2 * Math.log(u)),
      th = 2 * Math.PI * next();
    spare = r * Math.sin(th);
    return r * Math.cos(th);
  };
  rng.pick = (items) => items[Math.floor(next() * items.length)];
  return rng;
}
