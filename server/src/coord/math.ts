// Small frame helpers with the same shapes as @roundel/geometry (Pose3 = { R: row-major 3x3, t }), kept local
// so the hub's hot path has no dependency on a package that is still being written.

export type Vec3 = [number, number, number];

/** Rigid transform `world ← frame`: p_world = R · p_frame + t. R is 3×3 row-major. */
export interface Pose3 { R: number[]; t: Vec3 }

export function transformPoint(pose: Pose3, p: Vec3): Vec3 {
  const R = pose.R;
  return [
    R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + pose.t[0],
    R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + pose.t[1],
    R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + pose.t[2],
  ];
}

export function rotateVector(R: number[], p: Vec3): Vec3 {
  return [
    R[0] * p[0] + R[1] * p[1] + R[2] * p[2],
    R[3] * p[0] + R[4] * p[1] + R[5] * p[2],
    R[6] * p[0] + R[7] * p[1] + R[8] * p[2],
  ];
}

/** Inverse transform `frame ← world`. */
export function invertPose(pose: Pose3): Pose3 {
  const R = pose.R;
  const Rt = [R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8]];
  const t = rotateVector(Rt, pose.t);
  return { R: Rt, t: [-t[0], -t[1], -t[2]] };
}

/** Diagonal of R·diag(v)·Rᵀ: per-axis variance of a rotated diagonal Gaussian (exact for axis-aligned R). */
export function rotateVariance(R: number[], v: Vec3): Vec3 {
  return [
    R[0] * R[0] * v[0] + R[1] * R[1] * v[1] + R[2] * R[2] * v[2],
    R[3] * R[3] * v[0] + R[4] * R[4] * v[1] + R[5] * R[5] * v[2],
    R[6] * R[6] * v[0] + R[7] * R[7] * v[1] + R[8] * R[8] * v[2],
  ];
}

/** Inverse-variance fusion of independent per-axis Gaussians. */
export function fuseGaussian(means: Vec3[], variances: Vec3[]): { mean: Vec3; variance: Vec3 } {
  const mean: Vec3 = [0, 0, 0];
  const variance: Vec3 = [0, 0, 0];
  for (let k = 0; k < 3; k++) {
    let w = 0;
    let m = 0;
    for (let i = 0; i < means.length; i++) {
      const wi = 1 / variances[i][k];
      w += wi;
      m += wi * means[i][k];
    }
    mean[k] = m / w;
    variance[k] = 1 / w;
  }
  return { mean, variance };
}

export function validatePose(pose: Pose3, name: string): Pose3 {
  if (!pose || !Array.isArray(pose.R) || pose.R.length !== 9 || !pose.R.every(Number.isFinite))
    throw new Error(`${name}.R must be 9 finite numbers (3x3 row-major rotation)`);
  if (!Array.isArray(pose.t) || pose.t.length !== 3 || !pose.t.every(Number.isFinite))
    throw new Error(`${name}.t must be 3 finite numbers (metres)`);
  const R = pose.R;
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++) {
      const dot = R[i * 3] * R[j * 3] + R[i * 3 + 1] * R[j * 3 + 1] + R[i * 3 + 2] * R[j * 3 + 2];
      if (Math.abs(dot - (i === j ? 1 : 0)) > 1e-6) throw new Error(`${name}.R must be orthonormal (R·Rᵀ = I)`);
    }
  return pose;
}
