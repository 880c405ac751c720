// The vocabulary of registration from passes (joint-registration.ts): its options, per-camera and per-overlap results,
// the whole result, and the snapshot a worker thread solves.
import type { Pose3 } from '@roundel/geometry';
import type { FloorPose } from './registration.ts';
import type { View } from './joint-segments.ts';
import type { CamParams, Vec2 } from './joint-solve.ts';
import type { GridConfig } from '@roundel/protocol';

export interface JointRegistrationOptions {
  grid: GridConfig;
  slots?: string[];
  originSlot?: string;
  /** Starting poses `grid ← camera` (e.g. the registrations in use); default the grid layout. */
  initialPoses?: Record<string, Pose3>;
  /** Starting lags, ms (e.g. the ones in use). */
  initialLagsMs?: Record<string, number>;
  /** Ready when every camera's predicted 1-σ yaw, position and lag errors are at most these (default 0.066°, 1.66 mm, 3.3 ms: 3 σ inside 0.2°, 5 mm, 10 ms). */
  maxYawStdDeg?: number;
  maxPosStdM?: number;
  maxLagStdMs?: number;
  /** How far tape can put a camera from its grid place (default 3°, 0.12 m): a result that moves one further is refused. */
  maxPlacementYawDeg?: number;
  maxPlacementM?: number;
  /** A lag beyond ±this is refused, ms (default 500). */
  maxLagMs?: number;
  /** The fit's inlier RMS residual must stay under this, m (default 0.008). */
  maxResidualM?: number;
  /** Half length of a segment's window, ms (default 1000: a robot at cruise keeps its velocity; the views far from the hand-off give the lever arm for yaw), views of the other camera at most this far apart bridge a hand-off, ms (default 350). */
  halfWindowMs?: number;
  maxGapMs?: number;
  /** Unidentified markers of two cameras are one when their floor points are closer, m (default 0.35). */
  matchRadiusM?: number;
  /** Views kept per camera (default 30000, about 17 min at 30 fps). */
  maxViewsPerSlot?: number;
  /** Crossings solved per overlap, the newest (default 80): a solve runs in the hub's tick, so its cost is bounded however long the collection ran. */
  maxSegmentsPerOverlap?: number;
  /** Jitter of the phones' reported frame times, ms (1 σ, default 5): it moves a view along the track only. */
  timeJitterMs?: number;
  /**
   * Read the noise from the fit's residuals (joint-noise.ts: the views' variance factor across the track, the jitter
   * along it, never below timeJitterMs) instead of scaling the stated model by χ²/dof (default false: in the browser
   * rig it accepted fits 9–21 mm off where the stated model refused them).
   */
  estimateNoise?: boolean;
  /** Marker acceleration within a segment, m/s² (1 σ, default 0.01: a robot at cruise). */
  accelSigmaMps2?: number;
}

/** The data of one solve, structured-cloneable. */
export interface JointSnapshot {
  version: number;
  views: View[][];
  est: CamParams[];
}

export interface JointCamera {
  slot: string;
  pose: FloorPose;
  worldFromCamera: Pose3;
  lagMs: number;
  /** Predicted 1-σ errors from the information matrix (scaled by the fit's χ²/dof). */
  yawStdDeg: number;
  posStdM: number;
  lagStdMs: number;
  deltaYawDeg: number;
  deltaM: Vec2;
  views: number;
  ready: boolean;
  /** Why not ('' when ready), in words. */
  reason: string;
}

export interface JointOverlap {
  a: string;
  b: string;
  /** Segments (overlap views or hand-offs) used; moving ones by direction of travel, still ones. */
  segments: number;
  forward: number;
  backward: number;
  still: number;
  ready: boolean;
  /** What to do, in plain words ('' when nothing is missing). */
  guidance: string;
}

export interface JointResult {
  originSlot: string;
  cameras: JointCamera[];
  overlaps: JointOverlap[];
  rmsM: number;
  chi2PerDof: number;
  inliers: number;
  outliers: number;
  /** The noise the residuals show: frame-time jitter, ms, and the factor on the views' stated variances across the track. */
  timeJitterMs: number;
  acrossFactor: number;
  /** Coded markers' heading ties (two cameras reading one marker's heading at once) used and rejected as misreads. */
  yawTies: number;
  yawOutliers: number;
  /** Every camera ready and no guard rail against it. */
  ready: boolean;
  /** Why the result must not be accepted, in words (empty when ready). */
  refusals: string[];
}
