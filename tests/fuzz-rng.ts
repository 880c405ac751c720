// The fuzz suites' deterministic PRNG (geometry's mulberry32), so a failing case can be replayed from its seed.
import { mulberry32 } from '@roundel/geometry';

export function rng(seed: number) {
  const next = mulberry32(seed);
  return { next, int: (n: number) => Math.floor(next() * n), pick: <T>(xs: readonly T[]) => xs[Math.floor(next() * xs.length)] };
}
export type Rng = ReturnType<typeof rng>;
