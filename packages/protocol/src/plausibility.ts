import type { Detections } from './messages.ts';
import type { Pose } from './values.ts';

// What numbers can physically be: the hub checks every camera frame against these before any of it reaches the
// coordinator (`detectionsProblem`), and every pose against POSE_LIMITS before it is sent, recorded or published
// (`poseProblem`). The schema only says "a number"; these say "a number a phone and a robot can produce".

export interface PlausibilityLimits {
  /** Distance of `positionCam` from the camera centre, m (the marker must also lie in front: z > 0). */
  minRangeM: number;
  maxRangeM: number;
  /** Each component of `stdM`, m. */
  minStdM: number;
  maxStdM: number;
  /** `normalCam` must have length 1 ± this. */
  normalTolerance: number;
  /** Before clock sync: |captureTimeMs − hub clock| (a phone's clock may be off by this much), ms. */
  maxClockSkewMs: number;
  /** After clock sync (a full `ping.lastPong` exchange): |capture time in hub clock − receive time|, ms; before it, how far
   * a camera's send times may move from the clock offset its first message showed. */
  captureWindowMs: number;
  /** `processingMs`, ms. */
  maxProcessingMs: number;
}

export const DEFAULT_PLAUSIBILITY: Readonly<PlausibilityLimits> = Object.freeze({
  minRangeM: 0.05,
  maxRangeM: 50,
  minStdM: 1e-6,
  maxStdM: 1,
  normalTolerance: 0.01,
  maxClockSkewMs: 86_400_000,
  captureWindowMs: 5_000,
  maxProcessingMs: 10_000,
});

/** Bounds of every pose the hub sends (robots, dashboards, rosbridge, recordings). */
export const POSE_LIMITS = Object.freeze({
  /** |x|, |y|, |z| of a world position, m. */
  maxWorldM: 100_000,
  /** |v| per component, m/s. */
  maxSpeedMps: 1000,
  /** |covariance entry|, m²; diagonal ≥ 0. */
  maxVarianceM2: 1e6,
  /** latencyMs, and |timeMs − hub clock|, ms. */
  maxAgeMs: 60_000,
});

const fin = Number.isFinite;
const range = (x: number, lo: number, hi: number) => fin(x) && x >= lo && x <= hi;

/** The first implausible value of a camera frame as "field: value is outside lo–hi", or null when every value is plausible. */
export function detectionsProblem(
  d: Detections,
  receiveMs: number,
  /** hub − camera clock, ms, once a full clock sample exists; null before. */
  clockOffsetMs: number | null,
  l: PlausibilityLimits = DEFAULT_PLAUSIBILITY,
): string | null {
  const skew = d.captureTimeMs - receiveMs;
  if (!range(skew, -l.maxClockSkewMs, l.maxClockSkewMs)) {
    return `captureTimeMs: ${d.captureTimeMs} is more than ${l.maxClockSkewMs} ms from the hub clock (${receiveMs})`;
  }
  if (clockOffsetMs !== null && fin(clockOffsetMs)) {
    const age = receiveMs - (d.captureTimeMs + clockOffsetMs);
    if (!range(age, -l.captureWindowMs, l.captureWindowMs)) {
      return `captureTimeMs: ${d.captureTimeMs} is ${Math.round(age)} ms from the hub clock after clock sync; expected within ±${l.captureWindowMs} ms`;
    }
  }
  if (!range(d.processingMs, 0, l.maxProcessingMs)) return `processingMs: ${d.processingMs} is outside 0–${l.maxProcessingMs} ms`;
  const w = d.frameWidth,
    h = d.frameHeight;
  const diag = Math.hypot(w, h);
  const inU = (x: number) => range(x, -0.5, w - 0.5);
  const inV = (x: number) => range(x, -0.5, h - 0.5);
  for (let i = 0; i < d.targets.length; i++) {
    const t = d.targets[i];
    const at = `targets.${i}`;
    const e = t.ellipse;
    if (!inU(e.cx) || !inV(e.cy))
      return `${at}.ellipse: centre (${e.cx}, ${e.cy}) is outside the ${w}×${h} frame (-0.5–${w - 0.5}, -0.5–${h - 0.5})`;
    if (!(e.a <= diag)) return `${at}.ellipse.a: ${e.a} px is outside 0–${diag.toFixed(0)} px (the frame diagonal)`;
    if (!inU(t.u) || !inV(t.v)) return `${at}.u, v: (${t.u}, ${t.v}) is outside the ${w}×${h} frame (-0.5–${w - 0.5}, -0.5–${h - 0.5})`;
    const ed = t.edgeDistances;
    for (const k of ['left', 'right', 'top', 'bottom'] as const) {
      if (!range(ed[k], -diag, diag)) return `${at}.edgeDistances.${k}: ${ed[k]} px is outside ±${diag.toFixed(0)} px (the frame diagonal)`;
    }
    const p = t.positionCam;
    if (p) {
      const r = Math.hypot(p[0], p[1], p[2]);
      if (!range(r, l.minRangeM, l.maxRangeM)) return `${at}.positionCam: distance ${r} m is outside ${l.minRangeM}–${l.maxRangeM} m`;
      if (!(p[2] > 0)) return `${at}.positionCam: z = ${p[2]} m; a marker the camera sees lies in front of it (z > 0)`;
    }
    const n = t.normalCam;
    if (n) {
      const len = Math.hypot(n[0], n[1], n[2]);
      if (!range(len, 1 - l.normalTolerance, 1 + l.normalTolerance))
        return `${at}.normalCam: length ${len} is outside ${1 - l.normalTolerance}–${1 + l.normalTolerance} (a unit normal)`;
    }
    const s = t.stdM;
    if (s) {
      for (let k = 0; k < 3; k++)
        if (!range(s[k], l.minStdM, l.maxStdM)) return `${at}.stdM.${k}: ${s[k]} m is outside ${l.minStdM}–${l.maxStdM} m`;
    }
    if (t.yaw !== undefined && !range(t.yaw, -2 * Math.PI, 2 * Math.PI)) return `${at}.yaw: ${t.yaw} rad is outside ±2π`;
  }
  return null;
}

/** Why a pose must not leave the hub (a non-finite or absurd number), or null when it may. */
export function poseProblem(p: Pose, nowMs: number, l = POSE_LIMITS): string | null {
  for (let k = 0; k < 3; k++) {
    if (!range(p.position[k], -l.maxWorldM, l.maxWorldM))
      return `${p.targetId}.position.${k}: ${p.position[k]} is outside ±${l.maxWorldM} m`;
    if (!range(p.velocity[k], -l.maxSpeedMps, l.maxSpeedMps))
      return `${p.targetId}.velocity.${k}: ${p.velocity[k]} is outside ±${l.maxSpeedMps} m/s`;
  }
  if (p.covariance.length !== 9) return `${p.targetId}.covariance: ${p.covariance.length} entries, expected 9`;
  for (let k = 0; k < 9; k++) {
    const c = p.covariance[k];
    if (!range(c, k % 4 === 0 ? 0 : -l.maxVarianceM2, l.maxVarianceM2))
      return `${p.targetId}.covariance.${k}: ${c} is outside ${k % 4 === 0 ? 0 : -l.maxVarianceM2}–${l.maxVarianceM2} m²`;
  }
  if (!range(p.latencyMs, 0, l.maxAgeMs)) return `${p.targetId}.latencyMs: ${p.latencyMs} is outside 0–${l.maxAgeMs} ms`;
  if (p.timeMs !== undefined && !range(p.timeMs - nowMs, -l.maxAgeMs, l.maxAgeMs))
    return `${p.targetId}.timeMs: ${p.timeMs} is more than ${l.maxAgeMs} ms from the hub clock`;
  if (p.yaw !== undefined && !fin(p.yaw)) return `${p.targetId}.yaw: ${p.yaw} is not finite`;
  if (p.idConfidence !== undefined && !range(p.idConfidence, 0, 1)) return `${p.targetId}.idConfidence: ${p.idConfidence} is outside 0–1`;
  return null;
}

/** A camera's reported frame rate and processing time (status, deviceReport): 0–1000 fps, 0–60000 ms. */
export function statusProblem(s: { fps: number; msPerFrame: number }): string | null {
  if (!range(s.fps, 0, 1000)) return `fps: ${s.fps} is outside 0–1000`;
  if (!range(s.msPerFrame, 0, 60_000)) return `msPerFrame: ${s.msPerFrame} is outside 0–60000 ms`;
  return null;
}
