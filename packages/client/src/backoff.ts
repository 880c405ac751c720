/** Reconnect delays: initialMs · factor^attempt, capped at maxMs, spread by ±jitter (a fraction). */
export interface BackoffOptions {
  /** First delay, ms. Default 250. */
  initialMs: number;
  /** Longest delay, ms. Default 10000. */
  maxMs: number;
  /** Growth per failed attempt. Default 2. */
  factor: number;
  /** Random spread as a fraction of the delay, 0..1: delay · (1 ± jitter). Default 0.2; 0 for exact timings. */
  jitter: number;
}

export const DEFAULT_BACKOFF: Readonly<BackoffOptions> = Object.freeze({ initialMs: 250, maxMs: 10_000, factor: 2, jitter: 0.2 });

/** Validates backoff options; throws an Error naming the bad option and its allowed range. */
export function resolveBackoff(partial: Partial<BackoffOptions> | undefined): BackoffOptions {
  const b = { ...DEFAULT_BACKOFF, ...partial };
  const check = (name: keyof BackoffOptions, ok: boolean, range: string) => {
    if (!ok) throw new RangeError(`RoundelClient: backoff.${name} must be ${range}, got ${String(b[name])}`);
  };
  check('initialMs', Number.isFinite(b.initialMs) && b.initialMs >= 0, 'a number >= 0 (ms)');
  check('maxMs', Number.isFinite(b.maxMs) && b.maxMs >= b.initialMs, `a number >= initialMs (${b.initialMs} ms)`);
  check('factor', Number.isFinite(b.factor) && b.factor >= 1, 'a number >= 1');
  check('jitter', Number.isFinite(b.jitter) && b.jitter >= 0 && b.jitter <= 1, 'a fraction 0..1');
  return b;
}

/** Delay before reconnect attempt `attempt` (0 = first retry); `random` returns [0, 1). */
export function backoffDelayMs(b: BackoffOptions, attempt: number, random: () => number = Math.random): number {
  const base = Math.min(b.maxMs, b.initialMs * Math.pow(b.factor, Math.max(0, attempt)));
  const spread = b.jitter === 0 ? 1 : 1 + b.jitter * (2 * random() - 1);
  return Math.max(0, Math.min(b.maxMs, base * spread));
}
