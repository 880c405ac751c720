// Camera clock → hub clock, NTP-style: the offset of the sample with the smallest error bound in a sliding window,
// the bound being half its round trip plus what the two clocks may have drifted apart since (DRIFT_BOUND), so one
// quick exchange keeps the offset steady for minutes, and a slower one cannot move it until the quick one has aged.

/** One ping exchange. t0 = camera send, t1 = hub receive, t2 = hub send, t3 = camera receive (camera times in camera clock). */
export interface ClockSample {
  clientSendMs: number;
  serverReceiveMs: number;
  serverSendMs: number;
  clientReceiveMs: number;
}

export interface ClockSyncOptions {
  /** Ping samples kept (default 64: about 10 minutes at the cameras' one ping per 10 s); the smallest error bound wins. */
  windowSize?: number;
  /** One-way samples kept (default 1024, ~30 s of frames at 30 Hz); long, so a hub that is busy for a while does not inflate the bound. */
  oneWayWindowSize?: number;
}

/**
 * How fast two device clocks may drift apart, ms per ms (50 ppm: 3 ms a minute; quartz clocks are specified to
 * ±20-50 ppm each). An old sample's offset is that much less certain per ms of its age.
 */
export const DRIFT_BOUND = 50e-6;

export class ClockSync {
  readonly windowSize: number;
  readonly oneWayWindowSize: number;
  private oneWayMin = Infinity;
  private samples: { offsetMs: number; rttMs: number; atMs: number }[] = [];
  private oneWay: Float64Array = new Float64Array(0);
  private oneWayCount = 0;
  private oneWayNext = 0;
  private best: { offsetMs: number; rttMs: number } | undefined;

  constructor(options: ClockSyncOptions = {}) {
    const n = options.windowSize ?? 64;
    if (!Number.isInteger(n) || n < 1 || n > 10_000) throw new Error(`windowSize must be an integer in [1, 10000], got ${n}`);
    this.windowSize = n;
    const m = options.oneWayWindowSize ?? 1024;
    if (!Number.isInteger(m) || m < 1 || m > 1_000_000) throw new Error(`oneWayWindowSize must be an integer in [1, 1000000], got ${m}`);
    this.oneWayWindowSize = m;
    this.oneWay = new Float64Array(m);
  }

  /** Add a full exchange; returns this sample's { offsetMs, rttMs }. offset = hub − camera. */
  addSample(s: ClockSample): { offsetMs: number; rttMs: number } {
    for (const k of ['clientSendMs', 'serverReceiveMs', 'serverSendMs', 'clientReceiveMs'] as const)
      if (!Number.isFinite(s[k])) throw new Error(`clock sample ${k} must be a finite number`);
    const rttMs = s.clientReceiveMs - s.clientSendMs - (s.serverSendMs - s.serverReceiveMs);
    if (rttMs < 0) throw new Error(`clock sample has a negative round trip (${rttMs} ms): clientReceiveMs before clientSendMs?`);
    const offsetMs = (s.serverReceiveMs - s.clientSendMs + (s.serverSendMs - s.clientReceiveMs)) / 2;
    const sample = { offsetMs, rttMs, atMs: s.serverReceiveMs };
    this.samples.push(sample);
    if (this.samples.length > this.windowSize) this.samples.shift();
    const now = Math.max(...this.samples.map((x) => x.atMs));
    const bound = (x: { rttMs: number; atMs: number }) => x.rttMs / 2 + DRIFT_BOUND * Math.max(0, now - x.atMs);
    this.best = this.samples.reduce((a, b) => (bound(b) < bound(a) ? b : a));
    return { offsetMs, rttMs };
  }

  /** Hub-only estimate when just the camera's send time is known (a `ping` or a frame): offset ≤ hub receive − camera send, so the minimum over the window bounds it from above by the smallest one-way delay. */
  addOneWay(cameraSendMs: number, hubReceiveMs: number): void {
    const d = hubReceiveMs - cameraSendMs;
    if (!Number.isFinite(d)) return;
    const full = this.oneWayCount === this.oneWayWindowSize;
    const gone = full ? this.oneWay[this.oneWayNext] : Infinity;
    this.oneWay[this.oneWayNext] = d;
    this.oneWayNext = (this.oneWayNext + 1) % this.oneWayWindowSize;
    if (!full) this.oneWayCount++;
    if (d <= this.oneWayMin) this.oneWayMin = d;
    else if (gone === this.oneWayMin) {
      let min = Infinity;
      for (let i = 0; i < this.oneWayCount; i++) if (this.oneWay[i] < min) min = this.oneWay[i];
      this.oneWayMin = min;
    }
  }

  get synced(): boolean {
    return this.best !== undefined || this.oneWayCount > 0;
  }

  /** hub − camera, ms (0 before any sample). */
  get offsetMs(): number {
    if (this.best) return this.best.offsetMs;
    if (this.oneWayCount) return this.oneWayMin;
    return 0;
  }

  /** Round trip of the winning sample, ms (NaN when only one-way samples exist); the offset error is at most half of it. */
  get rttMs(): number {
    return this.best ? this.best.rttMs : NaN;
  }

  toHubTime(cameraMs: number): number {
    return cameraMs + this.offsetMs;
  }
}
