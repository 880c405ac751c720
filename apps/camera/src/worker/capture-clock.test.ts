import { describe, expect, it } from 'vitest';
import { CaptureClock, type Presented } from './capture-clock.ts';

/** A camera on a clock from boot: frame k at boot time BOOT_US + k·period (jittered), captured at epoch EPOCH0 + that. */
const BOOT_US = 39_926_565_700;
const EPOCH0 = 1_797_000_000_000;
const A = EPOCH0 - BOOT_US / 1000; // epoch = ts / 1000 + A

function rng(seed: number) {
  let s = seed >>> 0;
  return () => (s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32;
}

/** Frames at `fps` with timer jitter; each arrives after `delay(k)` ms; the preview presents all but every `skip`-th. */
function stream(n: number, fps: number, delay: (k: number) => number, skip = 0, seed = 1) {
  const r = rng(seed);
  const frames: { ts: number; arrival: number; capture: number }[] = [];
  for (let k = 0; k < n; k++) {
    const ts = Math.round((BOOT_US + (k * 1e6) / fps + (r() - 0.5) * 2000) / 100) * 100; // 0.1 ms stamps, ±1 ms jitter
    const capture = ts / 1000 + A;
    frames.push({ ts, arrival: capture + delay(k), capture });
  }
  const ts0 = frames[0].ts;
  const presented: Presented[] = frames
    .filter((_, k) => !(skip > 0 && k % skip === skip - 1))
    .map((f) => [(f.ts - ts0) / 1e6, f.capture + (r() - 0.5) * 0.1]);
  return { frames, presented };
}

describe('CaptureClock', () => {
  it('maps by the quickest delivery until the preview pairs, then exactly, and stays put when a quicker frame arrives', () => {
    const r = rng(7);
    // deliveries 8-30 ms, one quick (1 ms) late in the run: the running minimum would step by 7 ms there
    const { frames, presented } = stream(120, 30, (k) => (k === 100 ? 1 : 8 + 22 * r()), 7);
    const c = new CaptureClock();
    for (const f of frames.slice(0, 10)) c.noteArrival(f.ts, f.arrival);
    expect(c.offset()?.source).toBe('arrival');
    const before = c.offset()!.ms;
    expect(before - A).toBeGreaterThanOrEqual(8);
    for (let k = 10; k < 120; k++) {
      c.noteArrival(frames[k].ts, frames[k].arrival);
      // the page posts what it presented in batches of 4
      if (k % 4 === 0)
        c.notePresented(presented.filter((p) => p[0] * 1e6 + frames[0].ts <= frames[k].ts && p[0] * 1e6 + frames[0].ts > frames[k - 4].ts));
      if (k > 30) {
        const o = c.offset()!;
        expect(o.source).toBe('presented');
        expect(Math.abs(o.ms - A)).toBeLessThan(0.2);
      }
    }
    const f = frames[110];
    const t = c.epochOf(f.ts, f.arrival, EPOCH0 - 5_000_000);
    expect(t.source).toBe('presented');
    expect(Math.abs(t.ms - f.capture)).toBeLessThan(0.2);
  });

  it('pairs through a busy spell (the quickest delivery 25 ms, under a 15 fps period)', () => {
    const r = rng(3);
    const { frames, presented } = stream(60, 15, () => 25 + 40 * r(), 0, 5);
    const c = new CaptureClock();
    for (const f of frames) c.noteArrival(f.ts, f.arrival);
    c.notePresented(presented.slice(-32));
    expect(c.offset()?.source).toBe('presented');
    expect(Math.abs(c.offset()!.ms - A)).toBeLessThan(0.2);
  });

  it('does not pair frames of another stream, nor with too few frames, and ignores non-finite input', () => {
    const { frames } = stream(40, 30, () => 5);
    const other = stream(40, 30, () => 5, 0, 9).presented.map(([m, cap]): Presented => [m, cap + 12.3]);
    const c = new CaptureClock();
    for (const f of frames) c.noteArrival(f.ts, f.arrival);
    c.notePresented(other);
    // 12.3 ms later than the frames can have been captured: every pairing disagrees with the arrivals
    expect(c.offset()?.source).toBe('arrival');
    const few = new CaptureClock();
    for (const f of frames.slice(0, 3)) few.noteArrival(f.ts, f.arrival);
    few.notePresented(stream(3, 30, () => 5).presented);
    expect(few.offset()?.source).toBe('arrival');
    few.noteArrival(NaN, 5);
    few.noteArrival(1000, Infinity);
    few.notePresented([
      [NaN, 1],
      [0.1, Infinity],
      [-1, 5],
    ]);
    expect(Number.isFinite(few.offset()!.ms)).toBe(true);
  });

  it('takes a stamp already on the performance clock as it is, and the arrival when nothing is known', () => {
    const c = new CaptureClock();
    const origin = EPOCH0 - 60_000;
    // stamp 59.99 s on the performance clock, arriving at 60 s
    expect(c.epochOf(59_990_000, EPOCH0, origin)).toEqual({ ms: origin + 59_990, source: 'direct' });
    expect(c.epochOf(BOOT_US, EPOCH0, origin)).toEqual({ ms: EPOCH0, source: 'arrival' });
    expect(new CaptureClock().offset()).toBeNull();
  });
});
