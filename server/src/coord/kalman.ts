// Constant-velocity Kalman filter in 3D, one independent [position, velocity] filter per world axis.
import type { Vec3 } from '@roundel/geometry';

export interface CvState {
  timeMs: number;
  position: Vec3;
  velocity: Vec3;
  /** Per axis [var(p), cov(p,v), var(v)]. */
  cov: [number, number, number][];
}

/** Initial velocity variance of a new track, (m/s)². */
const INITIAL_VELOCITY_VAR = 1;

export function initState(timeMs: number, position: Vec3, variance: Vec3): CvState {
  return {
    timeMs,
    position: [...position] as Vec3,
    velocity: [0, 0, 0],
    cov: [0, 1, 2].map((k) => [variance[k], 0, INITIAL_VELOCITY_VAR] as [number, number, number]),
  };
}

/** Predict to `timeMs` with white-acceleration noise of spectral density q (m²/s³). A time in the past returns a copy. */
export function predict(s: CvState, timeMs: number, q: number): CvState {
  const dt = Math.max(0, (timeMs - s.timeMs) / 1000);
  const out: CvState = { timeMs: Math.max(timeMs, s.timeMs), position: [0, 0, 0], velocity: [0, 0, 0], cov: [] };
  const dt2 = dt * dt;
  for (let k = 0; k < 3; k++) {
    const [a, b, c] = s.cov[k];
    out.position[k] = s.position[k] + s.velocity[k] * dt;
    out.velocity[k] = s.velocity[k];
    out.cov.push([a + 2 * dt * b + dt2 * c + (q * dt2 * dt) / 3, b + dt * c + (q * dt2) / 2, c + q * dt]);
  }
  return out;
}

/** Measurement update with a position measurement z of per-axis variance r. Mutates and returns s. */
export function update(s: CvState, z: Vec3, r: Vec3): CvState {
  for (let k = 0; k < 3; k++) {
    const [a, b, c] = s.cov[k];
    const S = a + r[k];
    const kp = a / S;
    const kv = b / S;
    const innov = z[k] - s.position[k];
    s.position[k] += kp * innov;
    s.velocity[k] += kv * innov;
    s.cov[k] = [(1 - kp) * a, (1 - kp) * b, c - kv * b];
  }
  return s;
}

/** Position covariance, 3×3 row-major (diagonal: the axes are filtered independently). */
export function positionCovariance(s: CvState): number[] {
  return [s.cov[0][0], 0, 0, 0, s.cov[1][0], 0, 0, 0, s.cov[2][0]];
}
