/** Token bucket: `ratePerS` messages per second on average, bursts up to `burst`. */
export class TokenBucket {
  private tokens: number;
  private lastMs: number;
  constructor(
    readonly ratePerS: number,
    readonly burst: number,
    nowMs: number,
  ) {
    this.tokens = burst;
    this.lastMs = nowMs;
  }
  /** Takes one token; false when the bucket is empty (the message should be dropped). */
  take(nowMs: number): boolean {
    const elapsedS = Math.max(0, nowMs - this.lastMs) / 1000;
    this.lastMs = nowMs;
    this.tokens = Math.min(this.burst, this.tokens + elapsedS * this.ratePerS);
    if (this.tokens >= 1) {
      this.tokens -= 1;
      return true;
    }
    return false;
  }
}

/**
 * Decides what to do with each message of one connection: pass it, drop it with a `rateLimited` reply
 * (at most one reply per second), drop it silently, or close the connection after sustained abuse
 * (more than `closeAfterDrops` drops without a quiet second in between).
 */
export class RateLimiter {
  private bucket: TokenBucket;
  private drops = 0;
  private lastReplyMs = -Infinity;
  private lastDropMs = -Infinity;
  constructor(
    ratePerS: number,
    nowMs: number,
    private readonly closeAfterDrops = Math.max(100, ratePerS * 5),
  ) {
    this.bucket = new TokenBucket(ratePerS, Math.max(1, ratePerS), nowMs);
  }
  check(nowMs: number): 'pass' | 'reply' | 'drop' | 'close' {
    if (this.bucket.take(nowMs)) {
      if (nowMs - this.lastDropMs > 1000) this.drops = 0;
      return 'pass';
    }
    if (nowMs - this.lastDropMs > 1000) this.drops = 0;
    this.lastDropMs = nowMs;
    this.drops++;
    if (this.drops > this.closeAfterDrops) return 'close';
    if (nowMs - this.lastReplyMs >= 1000) {
      this.lastReplyMs = nowMs;
      return 'reply';
    }
    return 'drop';
  }
}
