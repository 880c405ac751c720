// Per-camera extras the dashboard shows: device reports, the drift of the camera clocks the coordinator keeps, and refused joins.
import type { CameraInfo, Cameras, DeviceReport, ErrorCode } from '@roundel/protocol';

type Clock = NonNullable<CameraInfo['clock']>;
type Rejection = NonNullable<Cameras['rejected']>[number];

/** Full ping samples kept per camera for the drift fit (at one ping per 10 s: about 10 minutes). */
const DRIFT_SAMPLES = 64;
/** The drift fit needs at least this many samples spanning this long. */
const DRIFT_MIN_SAMPLES = 4;
const DRIFT_MIN_SPAN_MS = 20_000;
/** Refused joins kept (and for how long). */
const MAX_REJECTIONS = 20;
const REJECTION_TTL_MS = 10 * 60_000;

/** The camera's previous exchange as sent in `ping.lastPong`. */
export interface LastPong {
  clientSendMs: number;
  serverTimeMs: number;
  clientReceiveMs: number;
}

/**
 * Checks a `lastPong` against what the hub can know: serverTimeMs is a hub time from the last 2 minutes, not in the
 * future, and the camera's receive time is not before its send time. Returns why it is unusable, or null.
 */
export function lastPongProblem(p: LastPong, hubNowMs: number): string | null {
  if (![p.clientSendMs, p.serverTimeMs, p.clientReceiveMs].every(Number.isFinite)) return 'lastPong times must be finite numbers';
  if (p.serverTimeMs > hubNowMs + 1 || p.serverTimeMs < hubNowMs - 120_000)
    return 'lastPong.serverTimeMs is not a pong time from this hub in the last 2 minutes';
  if (p.clientReceiveMs < p.clientSendMs) return 'lastPong.clientReceiveMs is before clientSendMs';
  if (p.clientReceiveMs - p.clientSendMs > 60_000) return 'lastPong round trip is longer than 60 s';
  return null;
}

/** A camera's clock as the coordinator estimates it (CoordinatorPort.cameraClock): rttMs null with one-way bounds only. */
export interface ClockEstimate {
  offsetMs: number;
  rttMs: number | null;
}

/**
 * Each device's full clock samples, for the drift fit and the sample count of CameraInfo.clock (kept across reconnects
 * and slot moves). The clock itself is the coordinator's (one per camera, read through the port); this keeps only the
 * history of the samples it measured.
 */
export class ClockDrift {
  private byDevice = new Map<string, { samples: { hubMs: number; offsetMs: number; rttMs: number }[]; count: number }>();

  /** One full exchange at hub time `hubMs`, with the offset and round trip the coordinator's clock measured for it. */
  add(deviceId: string, hubMs: number, s: { offsetMs: number; rttMs: number }): void {
    let c = this.byDevice.get(deviceId);
    if (!c) this.byDevice.set(deviceId, (c = { samples: [], count: 0 }));
    c.samples.push({ hubMs, offsetMs: s.offsetMs, rttMs: s.rttMs });
    if (c.samples.length > DRIFT_SAMPLES) c.samples.shift();
    c.count++;
  }

  /** CameraInfo.clock: the coordinator's estimate with this device's drift; undefined before a full sample. */
  info(deviceId: string, clock: ClockEstimate | null): Clock | undefined {
    const c = this.byDevice.get(deviceId);
    if (!c || !clock || clock.rttMs === null) return undefined;
    return { offsetMs: round(clock.offsetMs, 1), rttMs: round(clock.rttMs, 1), driftMsPerMin: driftMsPerMin(c.samples), samples: c.count };
  }
}

/**
 * Slope of the offset over hub time (ms per minute), from the samples whose round trip is within 2× the smallest
 * plus 2 ms (slow exchanges carry up to half their round trip of error); null until enough span exists.
 */
export function driftMsPerMin(samples: readonly { hubMs: number; offsetMs: number; rttMs: number }[]): number | null {
  if (samples.length < DRIFT_MIN_SAMPLES) return null;
  const minRtt = Math.min(...samples.map((s) => s.rttMs));
  const good = samples.filter((s) => s.rttMs <= 2 * minRtt + 2);
  if (good.length < DRIFT_MIN_SAMPLES) return null;
  const t0 = good[0].hubMs;
  const span = good[good.length - 1].hubMs - t0;
  if (span < DRIFT_MIN_SPAN_MS) return null;
  let st = 0,
    so = 0,
    stt = 0,
    sto = 0;
  for (const s of good) {
    const t = (s.hubMs - t0) / 60_000;
    st += t;
    so += s.offsetMs;
    stt += t * t;
    sto += t * s.offsetMs;
  }
  const n = good.length;
  const den = n * stt - st * st;
  return den > 0 ? round((n * sto - st * so) / den, 2) : null;
}

const round = (x: number, d: number) => Math.round(x * 10 ** d) / 10 ** d;

/** Each device's last `deviceReport`. */
export class DeviceReports {
  private byDevice = new Map<string, NonNullable<CameraInfo['deviceReport']>>();

  set(deviceId: string, m: DeviceReport, receivedMs: number): void {
    const r: NonNullable<CameraInfo['deviceReport']> = {
      results: m.results.map((x) => ({ width: x.width, height: x.height, fps: x.fps, msPerFrame: x.msPerFrame })),
      receivedMs,
    };
    if (m.userAgent) r.userAgent = m.userAgent;
    this.byDevice.set(deviceId, r);
  }

  get(deviceId: string): NonNullable<CameraInfo['deviceReport']> | undefined {
    return this.byDevice.get(deviceId);
  }
}

/** Camera joins the hub refused recently (a second phone on a taken slot), for the dashboard's banners. */
export class JoinRejections {
  private list: Rejection[] = [];

  add(r: {
    deviceId: string;
    slot?: string;
    name?: string;
    code: ErrorCode;
    message: string;
    timeMs: number;
    heldBy?: string | null;
  }): void {
    // One entry per device and slot: the newest attempt.
    this.list = this.list.filter((x) => !(x.deviceId === r.deviceId && x.slot === r.slot));
    const e: Rejection = { deviceId: r.deviceId, code: r.code, message: r.message.slice(0, 2000), timeMs: r.timeMs };
    if (r.slot) e.slot = r.slot;
    if (r.name) e.name = r.name.slice(0, 128);
    if (r.heldBy !== undefined) e.heldBy = r.heldBy;
    this.list.push(e);
    if (this.list.length > MAX_REJECTIONS) this.list.shift();
  }

  /** A device that joined after all is no longer a problem. */
  clear(deviceId: string): void {
    this.list = this.list.filter((x) => x.deviceId !== deviceId);
  }

  recent(nowMs: number): Rejection[] {
    this.list = this.list.filter((x) => nowMs - x.timeMs <= REJECTION_TTL_MS);
    return this.list.map((x) => ({ ...x }));
  }
}
