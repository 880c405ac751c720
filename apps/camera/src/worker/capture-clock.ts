// Capture times on the epoch clock from a camera's VideoFrame timestamps. Chromium stamps a camera's frames on its own
// capture clock (from boot), not the page's; the page learns each frame's capture time on its own clock only through
// requestVideoFrameCallback on the preview (captureTime, with mediaTime: the same timestamp counted from the player's
// first frame). Pairing the two gives the exact offset; without them, the smallest delivery delay seen is taken as
// zero, which drifts by milliseconds while quicker deliveries are still to come (a busy phone), and which the
// registration would read as a camera whose lag changes.

/** A frame the preview presented: its media time (s from the player's first frame) and capture time (epoch ms). */
export type Presented = [mediaTimeS: number, captureEpochMs: number];

/** How a capture time was found: the frame's own stamp on the page clock, the preview's pairing, or the quickest delivery. */
export type ClockSource = 'direct' | 'presented' | 'arrival';

/** Pairings kept: enough to outvote a stray match, few enough to follow a new stream within a second. */
const KEEP = 32;
/** Matched frames needed before the pairing is trusted, and how closely they must agree, ms. */
const MIN_MATCHES = 5;
const AGREE_MS = 0.6;

function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  const n = s.length;
  return n % 2 ? s[n >> 1] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

/**
 * The offset from a stream's frame timestamps (µs) to the epoch (ms): `epochOf(ts) = ts / 1000 + offset`. One per stream
 * (a new stream may run on another clock: make a new one).
 */
export class CaptureClock {
  /** Smallest (arrival − timestamp) seen, ms on the epoch clock. */
  private arrivalMs: number | null = null;
  private recentTs: number[] = [];
  private presented: Presented[] = [];
  /** The preview pairing's offset, ms, once MIN_MATCHES frames agree on it. */
  private pairedMs: number | null = null;

  /** A frame read from the stream: its timestamp (µs) and when it arrived (epoch ms). */
  noteArrival(tsUs: number, arrivalEpochMs: number): void {
    if (!(tsUs > 0) || !Number.isFinite(arrivalEpochMs)) return;
    const gap = arrivalEpochMs - tsUs / 1000;
    if (this.arrivalMs === null || gap < this.arrivalMs) this.arrivalMs = gap;
    this.recentTs.push(tsUs);
    if (this.recentTs.length > KEEP) this.recentTs.shift();
    this.pair();
  }

  /** Frames the preview presented (requestVideoFrameCallback's mediaTime and captureTime on the epoch clock). */
  notePresented(frames: readonly Presented[]): void {
    for (const [m, c] of frames) if (Number.isFinite(m) && m >= 0 && Number.isFinite(c)) this.presented.push([m, c]);
    if (this.presented.length > KEEP) this.presented.splice(0, this.presented.length - KEEP);
    this.pair();
  }

  /**
   * Pairs the recent stream frames with the presented ones. Their media times count from a first frame whose timestamp
   * is unknown, so each presented frame gives `captureEpoch − mediaTime` (the epoch of that first frame, B); a stream
   * frame then sits at B + (ts − ts₀) for the one ts₀ that puts it on a presented frame. The quickest delivery bounds the
   * search: a frame is captured at most as late as it arrived less that delivery (each stream frame is paired with the
   * latest presented capture no later than that bound, plus half a millisecond for rounding). The pairing is kept once
   * MIN_MATCHES frames give offsets within AGREE_MS of their median, and the delivery bound is under a frame period.
   */
  private pair(): void {
    if (this.arrivalMs === null || this.presented.length < MIN_MATCHES || this.recentTs.length < MIN_MATCHES) return;
    const caps = this.presented.map((p) => p[1]).sort((a, b) => a - b);
    const offsets: number[] = [];
    for (const ts of this.recentTs) {
      const bound = ts / 1000 + this.arrivalMs + 0.5;
      // latest presented capture at or before the bound (binary search)
      let lo = 0,
        hi = caps.length - 1,
        best = -1;
      while (lo <= hi) {
        const mid = (lo + hi) >> 1;
        if (caps[mid] <= bound) {
          best = mid;
          lo = mid + 1;
        } else hi = mid - 1;
      }
      if (best >= 0) offsets.push(caps[best] - ts / 1000);
    }
    if (offsets.length < MIN_MATCHES) return;
    const mid = median(offsets);
    const agree = offsets.filter((o) => Math.abs(o - mid) <= AGREE_MS);
    // most frames agree (a frame the preview skipped pairs with the one before and disagrees by a period)
    if (agree.length < MIN_MATCHES || agree.length < 0.6 * offsets.length) return;
    const offset = median(agree);
    // the pairing cannot make delivery quicker than zero, nor slower than a frame period at its quickest
    const periodMs = this.periodMs();
    const lead = this.arrivalMs - offset;
    if (lead < -AGREE_MS || (periodMs > 0 && lead > periodMs)) return;
    this.pairedMs = offset;
  }

  /** The median interval of the presented frames' media times, ms (0 when unknown). */
  private periodMs(): number {
    const m = this.presented.map((p) => p[0]).sort((a, b) => a - b);
    const d: number[] = [];
    for (let i = 1; i < m.length; i++) if (m[i] > m[i - 1]) d.push(1000 * (m[i] - m[i - 1]));
    return d.length ? median(d) : 0;
  }

  /** The quickest delivery's offset (ms, epoch − ts / 1000), or null before any frame. */
  arrivalOffsetMs(): number | null {
    return this.arrivalMs;
  }

  /** The offset in use (ms, epoch − ts / 1000) and where it comes from, or null before any frame. */
  offset(): { ms: number; source: Exclude<ClockSource, 'direct'> } | null {
    if (this.pairedMs !== null) return { ms: this.pairedMs, source: 'presented' };
    if (this.arrivalMs !== null) return { ms: this.arrivalMs, source: 'arrival' };
    return null;
  }

  /**
   * Capture time (epoch ms) of the frame stamped tsUs that arrived at nowEpochMs, given the context's clock (timeOrigin,
   * performance.now()): the stamp itself when it is on the performance clock, else the stamp mapped by offset(), never
   * later than its arrival; the arrival when nothing else is known.
   */
  epochOf(tsUs: number, nowEpochMs: number, timeOriginMs: number): { ms: number; source: ClockSource } {
    const tsMs = tsUs / 1000;
    const perfNow = nowEpochMs - timeOriginMs;
    if (tsMs > 0 && Math.abs(perfNow - tsMs) < 10_000) return { ms: timeOriginMs + tsMs, source: 'direct' };
    const o = tsMs > 0 ? this.offset() : null;
    if (o) return { ms: Math.min(nowEpochMs, tsMs + o.ms), source: o.source };
    return { ms: nowEpochMs, source: 'arrival' };
  }
}
