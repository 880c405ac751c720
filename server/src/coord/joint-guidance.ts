// What registration from passes says in words (joint-registration.ts): the guard rails that refuse a result, and per
// overlap what is still missing. Pure.
import type { JointCamera, JointOverlap, JointRegistrationOptions } from './joint-registration.ts';
import type { CamParams, Segment, SolveResult } from './joint-solve.ts';
import type { LagDrift } from './joint-lag-drift.ts';

type Limits = Required<
  Pick<
    JointRegistrationOptions,
    'maxPlacementYawDeg' | 'maxPlacementM' | 'maxLagMs' | 'maxResidualM' | 'maxYawStdDeg' | 'maxPosStdM' | 'maxLagStdMs'
  >
>;

/** Why a result must not be accepted, in words: beyond tape, beyond a pipeline's lag, a fit that does not explain its views. */
export function guardRails(cameras: JointCamera[], s: SolveResult, o: Limits): string[] {
  const refusals: string[] = [];
  for (const c of cameras) {
    if (Math.abs(c.deltaYawDeg) > o.maxPlacementYawDeg || Math.hypot(...c.deltaM) > o.maxPlacementM)
      refusals.push(
        `${c.slot} would turn ${c.deltaYawDeg.toFixed(2)}° and move ${(Math.hypot(...c.deltaM) * 1000).toFixed(0)} mm from where the grid puts it, more than tape placement can be off (${o.maxPlacementYawDeg}°, ${(o.maxPlacementM * 1000).toFixed(0)} mm): check the grid's spacing and the camera's slot, or the views were of different markers; the grid is kept`,
      );
    if (Math.abs(c.lagMs) > o.maxLagMs)
      refusals.push(
        `${c.slot} would be ${c.lagMs.toFixed(0)} ms late, beyond the ${o.maxLagMs} ms a camera pipeline can be: the lag model does not fit; the grid is kept`,
      );
  }
  if (s.inliers && s.rmsM > o.maxResidualM)
    refusals.push(
      `the cameras still disagree by ${(s.rmsM * 1000).toFixed(1)} mm RMS after fitting every pose and lag (limit ${(o.maxResidualM * 1000).toFixed(1)} mm): something the model does not know (a camera that moved or is tilted, a wrong marker match) — it would be worse than the grid`,
    );
  if (s.inliers && !s.converged)
    refusals.push(
      `the fit did not settle within its steps: views that pull it different ways (two markers taken for one, a camera that moved); it is not trusted`,
    );
  if (s.inliers && s.outliers > 0.2 * (s.inliers + s.outliers))
    refusals.push(`${s.outliers} of ${s.inliers + s.outliers} views disagree with the fit (over 20 %): it is not trusted`);
  return refusals;
}

/** A lag that changed while collecting (joint-lag-drift.ts), in words; lags relative to the least late camera (`minMs`). */
export function lagDriftRefusal(slot: string, d: LagDrift, minMs: number): string {
  return `${slot}'s frames ${d.secondMs > d.firstMs ? 'got later' : 'got earlier'} while collecting: ${(d.firstMs - minMs).toFixed(0)} ms behind in the first half of the crossings, ${(d.secondMs - minMs).toFixed(0)} ms in the second (±${d.stdMs.toFixed(1)} ms). No one lag fits, so its position would be off along the travel: restart the registration once the phone runs steadily (a busy or overheating phone, a camera app that restarted)`;
}

/** Per overlap: its crossings by direction of travel (and still ones), and what to do while a camera in it is not ready. */
export function overlapGuidance(
  overlaps: [number, number][],
  slotIds: string[],
  segs: Segment[],
  est: CamParams[],
  cameras: JointCamera[],
  o: Limits,
): JointOverlap[] {
  return overlaps
    .map(([ia, ib]) => {
      const key = `${slotIds[ia]}|${slotIds[ib]}`;
      const diagonal = Math.abs(est[ia].tx - est[ib].tx) > 0.05 && Math.abs(est[ia].ty - est[ib].ty) > 0.05;
      const mine = segs.filter((g) => g.overlap === key);
      let forward = 0,
        backward = 0,
        still = 0;
      const dir = [est[ib].tx - est[ia].tx, est[ib].ty - est[ia].ty];
      for (const g of mine) {
        const sp = Math.hypot(g.v[0], g.v[1]);
        if (sp < 0.03) still++;
        else if (g.v[0] * dir[0] + g.v[1] * dir[1] >= 0) forward++;
        else backward++;
      }
      const pending = [cameras[ia], cameras[ib]].filter((c) => !c.ready);
      let guidance = '';
      if (pending.length) {
        const moving = forward + backward;
        if (!mine.length) guidance = diagonal ? '' : `drive a robot through ${key} (no crossing seen there yet)`;
        else if (still === 0 && (forward === 0 || backward === 0) && pending.some((c) => c.lagStdMs > o.maxLagStdMs))
          guidance = `drive through ${key} the other way too, or stop a marker in this overlap for 2 s (until then a lag and an offset along the travel look alike)`;
        else {
          const ratio = Math.max(
            ...pending.map((c) => Math.max(c.yawStdDeg / o.maxYawStdDeg, c.posStdM / o.maxPosStdM, c.lagStdMs / o.maxLagStdMs)),
          );
          const passes = Math.max(1, moving / 2);
          const more = Math.max(1, Math.ceil(passes * (ratio * ratio - 1)));
          guidance = `drive through ${key} ${more === 1 ? 'once more' : `${more} more times`} (${pending.map((c) => `${c.slot}: ${c.reason}`).join('; ')})`;
        }
      }
      return {
        a: slotIds[ia],
        b: slotIds[ib],
        segments: mine.length,
        forward,
        backward,
        still,
        ready: !pending.length && mine.length > 0,
        guidance,
      };
    })
    .filter((x) => x.segments > 0 || x.guidance !== '');
}
