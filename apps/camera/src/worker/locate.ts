// Detector targets → protocol targets: true-centre pixel, camera-frame pose and edge distances. No DOM, runs in the worker.
import { resolvePoseByCode, type Target } from '@roundel/detector';
import { ellipseToPose, projectPoint, undistortPixel, type CameraModel } from '@roundel/geometry';
import { computeEdgeDistances, type DetectedTarget } from '@roundel/protocol';
import type { LocateSettings } from './messages.ts';

/**
 * The calibration to use for a width x height frame: the calibrated model itself, or a uniformly scaled copy when the
 * aspect ratio matches (same sensor crop); null when it cannot apply.
 */
export function cameraForFrame(cal: CameraModel | null, width: number, height: number): CameraModel | null {
  if (!cal) return null;
  if (cal.width === width && cal.height === height) return cal;
  const s = width / cal.width;
  if (Math.abs(height / cal.height - s) > 1e-3) return null;
  // pixel centres at integers: u' + 0.5 = s (u + 0.5)
  return { ...cal, width, height, fx: cal.fx * s, fy: cal.fy * s, cx: (cal.cx + 0.5) * s - 0.5, cy: (cal.cy + 0.5) * s - 0.5 };
}

const clampAngle = (a: number) => {
  let x = a;
  while (x <= -Math.PI / 2) x += Math.PI;
  while (x > Math.PI / 2) x -= Math.PI;
  return x;
};

/**
 * One protocol target per detector target; a pose failure leaves positionCam/normalCam/stdM null and u, v at the ellipse centre.
 * Decoded targets also get id, idConfidence and yaw (the code's zero phase in the marker plane, see DetectedTarget), and
 * their code picks between the two solutions of the conic pose.
 */
export function locateTargets(targets: Target[], cam: CameraModel, s: LocateSettings, width: number, height: number): DetectedTarget[] {
  const out: DetectedTarget[] = [];
  const codeCamera = {
    project: (p: [number, number, number]) => projectPoint(cam, p),
    unproject: (u: number, v: number) => undistortPixel(cam, u, v),
  };
  for (const t of targets) {
    const o = t.outer;
    const ellipse = {
      cx: o.cx,
      cy: o.cy,
      a: Math.max(o.a, o.b),
      b: Math.min(o.a, o.b),
      angle: clampAngle(o.a >= o.b ? o.angle : o.angle + Math.PI / 2),
    };
    const d: DetectedTarget = {
      ellipse,
      u: o.cx,
      v: o.cy,
      positionCam: null,
      normalCam: null,
      stdM: null,
      // distance from the ellipse's axis-aligned extent to each frame edge, px: the protocol's definition
      edgeDistances: computeEdgeDistances(ellipse, width, height),
      score: Math.min(1, Math.max(0, t.score)),
    };
    if (typeof t.id === 'number') {
      d.id = t.id;
      d.idConfidence = Math.min(1, Math.max(0, t.idConfidence ?? 0));
      if (t.yaw !== undefined) d.yaw = t.yaw; // image angle until the pose gives the plane's
    }
    try {
      const p = ellipseToPose(cam, ellipse, s.outerDiameterM, {
        inner: t.inner,
        innerDiameterM: s.innerDiameterM,
        pixelNoisePx: s.pixelNoisePx,
      });
      if (p.position.every(Number.isFinite) && p.centrePx.every(Number.isFinite)) {
        const r = resolvePoseByCode(t, p, p.alternative, codeCamera, { discriminationPx: p.discriminationPx });
        // the centre's pixel, weighted like the plane (the two solutions' centres differ by a fraction of a pixel)
        d.u = r.weight * p.centrePx[0] + (1 - r.weight) * p.alternative.centrePx[0];
        d.v = r.weight * p.centrePx[1] + (1 - r.weight) * p.alternative.centrePx[1];
        d.positionCam = r.position;
        d.normalCam = r.normal;
        if (d.id !== undefined && r.yawRad !== null && Number.isFinite(r.yawRad)) d.yaw = r.yawRad;
        d.stdM = p.stdM.every((x) => Number.isFinite(x) && x >= 0) ? p.stdM : null;
      }
    } catch {
      // degenerate ellipse: keep the 2D detection without a pose
    }
    out.push(d);
  }
  return out;
}
