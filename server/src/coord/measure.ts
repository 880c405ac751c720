// Measuring one camera frame: its capture time on the hub clock (with the camera's lag taken off) and each
// detection's world point, variance and heading.
import type { CameraModel, Detections } from '@roundel/protocol';
import { rotateVariance, transformPoint, type Vec3 } from '@roundel/geometry';
import type { CameraLag } from './lag.ts';
import type { Slot } from './grid.ts';
import type { Camera, CoordCore, Det } from './types.ts';

/** A measured lag is applied once its standard deviation is at most this, ms. */
const APPLY_LAG_MAX_STD_MS = 8;
/**
 * The overlaps' lag replaces a registration's once they differ by more than this (ms; the registration must put each
 * lag within 10 ms) and this many standard deviations of their difference.
 */
const LAG_CHANGED_MS = 10;
const LAG_CHANGED_SIGMAS = 4;

/** Heading about world z of a detection's zero-phase direction (DetectedTarget.yaw in its marker plane). */
export function worldYaw(R: number[], yawPlane: number, normalCam: readonly number[] | null): number | undefined {
  // plane normal toward the camera; without one, the floor's (world +z) seen from the camera
  const n = normalCam ?? [R[6], R[7], R[8]];
  const ln = Math.hypot(n[0], n[1], n[2]);
  if (!(ln > 0)) return undefined;
  const n0 = n[0] / ln,
    n1 = n[1] / ln,
    n2 = n[2] / ln;
  let x0 = 1 - n0 * n0,
    x1 = -n0 * n1,
    x2 = -n0 * n2;
  const lx = Math.hypot(x0, x1, x2);
  if (lx < 1e-9) return undefined;
  x0 /= lx;
  x1 /= lx;
  x2 /= lx;
  const y0 = x1 * n2 - x2 * n1,
    y1 = x2 * n0 - x0 * n2,
    y2 = x0 * n1 - x1 * n0;
  const c = Math.cos(yawPlane),
    sn = Math.sin(yawPlane);
  const d = [c * x0 + sn * y0, c * x1 + sn * y1, c * x2 + sn * y2];
  const wx = R[0] * d[0] + R[1] * d[1] + R[2] * d[2],
    wy = R[3] * d[0] + R[4] * d[1] + R[5] * d[2];
  return Math.hypot(wx, wy) > 1e-6 ? Math.atan2(wy, wx) : undefined;
}

/** Ray through pixel (u, v) (no distortion correction) to the floor z = 0 of the world. */
export function floorPoint(slot: Slot, model: CameraModel, u: number, v: number): Vec3 | null {
  const dir: Vec3 = [(u - model.cx) / model.fx, (v - model.cy) / model.fy, 1];
  const R = slot.worldFromCamera.R,
    t = slot.worldFromCamera.t;
  const dz = R[6] * dir[0] + R[7] * dir[1] + R[8] * dir[2];
  if (Math.abs(dz) < 1e-9) return null;
  const k = -t[2] / dz;
  if (k <= 0) return null;
  return transformPoint(slot.worldFromCamera, [dir[0] * k, dir[1] * k, k]);
}

/**
 * A camera's lag and where it comes from; `apply`: it corrects the capture times. A lag a registration solved (with the
 * poses, over every crossing) is applied while the overlaps' running measurement agrees with it; the overlaps' is
 * applied where no registration solved one, or once it differs from the registration's by more than LAG_CHANGED_MS
 * and LAG_CHANGED_SIGMAS of their difference (the lag changed since: a phone that got busy). The overlaps' measurement
 * is only applied to a registered camera: before registration a placement offset along the travel reads as a lag.
 * A lag is applied when it is known (standard deviation ≤ APPLY_LAG_MAX_STD_MS) and beyond 3 of them.
 */
export function appliedLag(
  core: CoordCore,
  cam: Camera,
  lags: Map<string, CameraLag>,
): { lag: CameraLag; source: 'overlaps' | 'registration'; apply: boolean } | null {
  const m = lags.get(cam.slot);
  const known = (l: CameraLag) => l.stdMs <= APPLY_LAG_MAX_STD_MS;
  const ok = (l: CameraLag) => known(l) && l.ms >= 3 * l.stdMs;
  const seeded = cam.seededLag;
  const registered = core.registered.has(cam.slot);
  const changed =
    m !== undefined &&
    seeded !== undefined &&
    Math.abs(m.ms - seeded.ms) > Math.max(LAG_CHANGED_MS, LAG_CHANGED_SIGMAS * Math.hypot(m.stdMs, seeded.stdMs));
  if (m && known(m) && (!seeded || (registered && changed))) return { lag: m, source: 'overlaps', apply: ok(m) && registered };
  if (seeded) return { lag: seeded, source: 'registration', apply: ok(seeded) };
  return m ? { lag: m, source: 'overlaps', apply: false } : null;
}

/**
 * The frame's times in hub clock: `reportedMs` (its capture time as the camera stamps it) and `captureMs` (with the
 * camera's applied lag taken off: the frame shows the world `lagMs` before the time it reports). Fusion and the filter
 * use captureMs; poses are published predicted forward to reportedMs (so a late camera's poses neither lag nor stall).
 */
export function frameTimes(
  core: CoordCore,
  cam: Camera,
  msg: Detections,
  receiveTimeMs: number,
): { reportedMs: number; captureMs: number; lagMs: number } {
  if (!cam.fullClockSamples) cam.clock.addOneWay(msg.captureTimeMs + msg.processingMs, receiveTimeMs);
  const reportedMs = cam.clock.toHubTime(msg.captureTimeMs);
  const applied = appliedLag(core, cam, core.lag.lags());
  const lagMs = applied?.apply ? applied.lag.ms : 0;
  const captureMs = reportedMs - lagMs;
  core.lagInUse.set(cam.slot, lagMs);
  return { reportedMs, captureMs, lagMs };
}

/** World measurements of a frame: point (positionCam, or a calibrated pixel's ray to the floor), variance in world axes, heading. */
export function measure(core: CoordCore, cam: Camera, slot: Slot | undefined, msg: Detections): Det[] {
  const s = core.settingsValue;
  const dets: Det[] = [];
  for (const t of msg.targets) {
    let z: Vec3 | null = null;
    let r: Vec3 = [0, 0, 0];
    if (slot) {
      const std = t.stdM ?? [s.tracking.defaultStdM, s.tracking.defaultStdM, s.tracking.defaultStdM];
      const varCam: Vec3 = [Math.max(std[0] ** 2, 1e-10), Math.max(std[1] ** 2, 1e-10), Math.max(std[2] ** 2, 1e-10)];
      if (t.positionCam) z = transformPoint(slot.worldFromCamera, t.positionCam as Vec3);
      else if (cam.model) z = floorPoint(slot, cam.model, t.u, t.v);
      r = rotateVariance(slot.worldFromCamera.R, varCam);
    }
    const det: Det = { z, r, id: t.id, conf: t.idConfidence ?? 1, u: t.u, v: t.v, edges: t.edgeDistances };
    if (t.id !== undefined && t.yaw !== undefined && slot) det.yawWorld = worldYaw(slot.worldFromCamera.R, t.yaw, t.normalCam);
    dets.push(det);
  }
  return dets;
}
