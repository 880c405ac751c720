// End-to-end evaluation: every pose against the rendered truth, gaps, registration against the rendered placement,
// and what the hand-off policy needs of each phone.
//
// World frame: the hub's world is the origin camera's (r0c0) floor frame — x along its image u, y along its image −v,
// origin below it — placed at r0c0's nominal slot position. Its real placement error therefore moves the whole world,
// so the truth is expressed in that frame (`toOriginFrame` in @roundel/scene: rotate by −yaw₀ about the real r0c0 nadir,
// shift to the nominal position), and registrations are compared with `trueFloorPoseInOriginFrame`.
import type { HandoffEvent, RegistrationMessage } from '@roundel/protocol';
import { cameraTruth, phaseFrames, trueFloorPoseInOriginFrame, type MarkerTruth, type RigCamera, type Vec2 } from '@roundel/scene';
import type { E2ERun, RobotPose } from './e2e-run.ts';
import type { ScenarioResult } from './e2e-helpers.ts';

// ---------------------------------------------------------------- evaluation

export function percentile(xs: number[], p: number): number {
  if (!xs.length) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.max(0, Math.ceil((p / 100) * s.length) - 1))];
}

/** Scene time (s) that phone `slot` showed at epoch time t: its frame's index, extrapolated to t when `extrapolate`. */
export function sceneTimeAt(run: E2ERun, slot: string, t: number, extrapolate: boolean): number | null {
  const p = run.phones.find((x) => x.slot === slot);
  const f = p?.frameAt(t, run.gen[slot]);
  if (!f) return null;
  return f.index / run.scene.fps + (extrapolate ? Math.max(0, t - f.captureEpochMs) / 1000 : 0);
}

/** World truth (hub frame) of a target at scene time s, by interpolating the per-frame truth. */
export function truthAt(run: E2ERun, sceneS: number): MarkerTruth[] {
  const f = Math.max(0, Math.min(run.rendered.truth.length - 1, sceneS * run.scene.fps));
  const i = Math.floor(f),
    j = Math.min(i + 1, run.rendered.truth.length - 1),
    w = f - i;
  return run.rendered.truth[i].map((a) => {
    const b = run.rendered.truth[j].find((x) => x.target === a.target) ?? a;
    return { ...a, hub: [a.hub[0] + w * (b.hub[0] - a.hub[0]), a.hub[1] + w * (b.hub[1] - a.hub[1])] as Vec2 };
  });
}

export interface PoseError {
  pose: RobotPose;
  sceneS: number;
  target: number;
  errorM: number;
  trueCaptureEpochMs: number;
}

/** A phone's video lag against its stamps (the scene's videoLagS), s. */
export const videoLagOf = (run: E2ERun, slot: string) => run.scene.videoLagS?.[slot] ?? 0;

/**
 * World time at epoch t as the least late phone shows it (scene s): the hub corrects every camera's lag behind the least
 * late one (its video's delay against its stamps, and a file player that fell behind), so a pose at hub time t is where
 * the robot was when the least late phone's frame of t was taken.
 */
export function worldSceneS(run: E2ERun, t: number): number | null {
  let best: number | null = null;
  for (const p of run.phones) {
    const s = sceneTimeAt(run, p.slot, t, true);
    if (s !== null) best = Math.max(best ?? -Infinity, s - videoLagOf(run, p.slot));
  }
  return best;
}

/**
 * Each pose against the truth at the world time of the least late phone at the pose time: the hub corrects every
 * registered camera's measured lag behind the least late one (a video late against its stamps, or a file player that
 * fell behind), in every scene. The pose is matched to the nearest target.
 */
export function poseErrors(run: E2ERun, poses: RobotPose[]): PoseError[] {
  const out: PoseError[] = [];
  for (const rp of poses) {
    const p = rp.pose,
      t = p.timeMs ?? NaN;
    const cams = p.cameras ?? [];
    const sceneS = worldSceneS(run, t);
    if (sceneS === null) continue;
    let best = Infinity,
      target = -1;
    for (const m of truthAt(run, sceneS)) {
      const e = Math.hypot(p.position[0] - m.hub[0], p.position[1] - m.hub[1]);
      if (e < best) {
        best = e;
        target = m.target;
      }
    }
    if (target < 0) continue;
    const caps = cams
      .map((c) => run.phones.find((x) => x.slot === c)?.frameAt(t, run.gen[c])?.captureEpochMs)
      .filter((x): x is number => x !== undefined);
    out.push({ pose: rp, sceneS, target, errorM: best, trueCaptureEpochMs: caps.length ? Math.min(...caps) : t });
  }
  return out;
}

/** Largest number of consecutive scene frames without a pose of a track, within [fromMs, toMs]. */
export function largestGapFrames(run: E2ERun, poses: RobotPose[], fromMs: number, toMs: number): { frames: number; atMs: number } {
  const ts = poses
    .map((p) => p.pose.timeMs ?? 0)
    .filter((t) => t >= fromMs && t <= toMs)
    .sort((a, b) => a - b);
  const period = 1000 / run.scene.fps;
  let worst = { frames: ts.length ? 0 : Infinity, atMs: fromMs };
  const edges = [fromMs, ...ts, toMs];
  for (let i = 1; i < edges.length; i++) {
    const missed = Math.round((edges[i] - edges[i - 1]) / period) - 1;
    if (missed > worst.frames) worst = { frames: missed, atMs: edges[i - 1] };
  }
  return worst;
}

/** Registration result vs the rendered placement: per slot yaw error (deg) and position error (m). */
export function registrationErrors(
  run: E2ERun,
  accepted: RegistrationMessage,
): { slot: string; yawErrDeg: number; posErrM: number; renderedYawDeg: number; renderedOffsetMm: number }[] {
  return accepted.cameras.map((c) => {
    const R = c.worldFromCamera.R,
      t = c.worldFromCamera.t;
    const theta = Math.atan2(R[3], R[0]);
    const truth = trueFloorPoseInOriginFrame(run.scene.rig, c.slot);
    const cam = run.scene.rig.cameras.find((x) => x.slot === c.slot) as RigCamera;
    const d = Math.atan2(Math.sin(theta - truth.theta), Math.cos(theta - truth.theta));
    return {
      slot: c.slot,
      yawErrDeg: (d * 180) / Math.PI,
      posErrM: Math.hypot(t[0] - truth.tx, t[1] - truth.ty),
      renderedYawDeg: cam.error.yawDeg,
      renderedOffsetMm: Math.hypot(cam.error.dxM, cam.error.dyM) * 1000,
    };
  });
}

/** Per scene frame and camera: the target is wholly in view; the hand-off policy wants the camera running. */
export interface PolicyNeed {
  inView: boolean[];
  needed: boolean[];
  /** Per target index: wholly in view. */ byTarget: Record<number, boolean[]>;
}

/**
 * Frames the hand-off policy needs a camera to process: whenever a target is wholly in its view, while a neighbour sees
 * a target within `edgeThreshold` of their shared edge (the hold rule; both edges for a diagonal neighbour), and for
 * `pauseAfterMisses` frames after either ends (a camera pauses only after that many frames without a target).
 */
export function policyNeeds(
  run: E2ERun,
  from: number,
  to: number,
  s: { edgeThreshold: number; pauseAfterMisses: number },
): Record<string, PolicyNeed> {
  const { rig } = run.scene;
  const out: Record<string, PolicyNeed> = {};
  const seen = rig.cameras.map((c) => run.rendered.truth.map((m) => cameraTruth(run.scene, c, m)));
  rig.cameras.forEach((cam, ci) => {
    const inView: boolean[] = [],
      needed: boolean[] = [];
    const byTarget: Record<number, boolean[]> = {};
    for (const tg of run.scene.targets.keys()) byTarget[tg] = [];
    let last = -Infinity;
    for (let f = from; f < to; f++) {
      const mine = seen[ci][f].some((t) => t.inFrame);
      for (const tg of run.scene.targets.keys()) byTarget[tg].push(seen[ci][f].some((t) => t.inFrame && t.target === tg));
      let held = false;
      rig.cameras.forEach((nb, ni) => {
        const dr = cam.row - nb.row,
          dc = cam.col - nb.col;
        if (ni === ci || Math.abs(dr) > 1 || Math.abs(dc) > 1) return;
        const W = nb.model.width,
          H = nb.model.height;
        for (const t of seen[ni][f]) {
          if (!t.inFrame) continue;
          // the centre's distance to the edge(s) facing `cam`
          const u = t.centrePx[0],
            v = t.centrePx[1];
          const nearX = dc === 0 || (dc > 0 ? W - 1 - u : u) < s.edgeThreshold * W;
          const nearY = dr === 0 || (dr > 0 ? H - 1 - v : v) < s.edgeThreshold * H;
          if (nearX && nearY) held = true;
        }
      });
      if (mine || held) last = f;
      inView.push(mine);
      needed.push(mine || held || f - last <= s.pauseAfterMisses);
    }
    out[cam.slot] = { inView, needed, byTarget };
  });
  return out;
}

/** Processed-counter value at epoch t (linear between samples). */
export function countAt(samples: [number, number][], t: number): number {
  const s = samples.filter((x) => Number.isFinite(x[1]));
  if (!s.length) return NaN;
  if (t <= s[0][0]) return s[0][1];
  for (let i = 1; i < s.length; i++)
    if (s[i][0] >= t) return s[i - 1][1] + ((t - s[i - 1][0]) / (s[i][0] - s[i - 1][0])) * (s[i][1] - s[i - 1][1]);
  return s[s.length - 1][1];
}

/** Whether `slot` was running (not paused) at hub time t, from the hub's pause/resume events. */
export function runningAt(events: HandoffEvent[], slot: string, t: number): boolean {
  let running = true;
  for (const e of events) {
    if (e.timeMs > t) break;
    if (e.camera !== slot) continue;
    if (e.kind === 'pause') running = false;
    if (e.kind === 'resume' || e.kind === 'join') running = true;
  }
  return running;
}

export interface HandoffCheck {
  slot: string;
  /** Frames in the evaluation window; processed by the phone; wholly in view (the absolute minimum); needed by the policy. */
  frames: number;
  processed: number;
  inView: number;
  needed: number;
  /** Frames the policy does not need during which the hub had the camera paused (fraction). */
  pausedWhenIdle: number;
  /** Hand-offs into this camera: when the hub resumed it and when the target left the camera it came from (hub ms). */
  entries: { target: number; fromSlot: string; resumedBeforeExit: boolean; exitMs: number; marginMs: number }[];
}

/** Per phone: frames processed against the policy's minimum, pause while idle, and resume before each hand-off. */
export function handoffChecks(run: E2ERun, r: ScenarioResult): HandoffCheck[] {
  const out: HandoffCheck[] = [];
  const events = [...run.events].sort((a, b) => a.timeMs - b.timeMs);
  const [, crossEnd] = phaseFrames(run.scene, 'crossing');
  const ranges = run.phones.map((p) => [
    p.frameAt(r.crossFromMs, run.gen[p.slot])?.index ?? 0,
    Math.min(crossEnd, (p.frameAt(r.crossToMs, run.gen[p.slot])?.index ?? 0) + 1),
  ]);
  const lo = Math.min(...ranges.map((x) => x[0])),
    hi = Math.max(...ranges.map((x) => x[1]));
  const needs = policyNeeds(run, lo, hi, r.handoff);
  run.phones.forEach((p, i) => {
    const [a, b] = ranges[i];
    const need = needs[p.slot];
    const slice = (xs: boolean[]) => xs.slice(a - lo, b - lo);
    const inView = slice(need.inView),
      needed = slice(need.needed);
    const processed = countAt(r.counters[p.slot], r.crossToMs) - countAt(r.counters[p.slot], r.crossFromMs);
    let idle = 0,
      idlePaused = 0;
    for (let f = a; f < b; f++) {
      if (needed[f - a]) continue;
      idle++;
      const t = p.captureOf(f, run.gen[p.slot]);
      if (t !== null && !runningAt(events, p.slot, t)) idlePaused++;
    }
    const entries: HandoffCheck['entries'] = [];
    for (const [tg, mine] of Object.entries(need.byTarget)) {
      for (let f = a + 1; f < b; f++) {
        if (!mine[f - lo] || mine[f - lo - 1]) continue;
        // target tg enters this camera's view: which neighbour had it, and when did it leave that one?
        for (const q of run.phones) {
          if (q === p) continue;
          const qv = needs[q.slot].byTarget[Number(tg)];
          if (!qv[f - lo - 1]) continue;
          let x = f - lo;
          while (x < qv.length && qv[x]) x++;
          if (x >= qv.length) continue;
          const exitMs = q.captureOf(x + lo, run.gen[q.slot]);
          if (exitMs === null) continue;
          const resumed = events.filter((e) => e.camera === p.slot && e.kind === 'resume' && e.timeMs <= exitMs).at(-1);
          const ok = runningAt(events, p.slot, exitMs);
          entries.push({
            target: Number(tg),
            fromSlot: q.slot,
            resumedBeforeExit: ok,
            exitMs,
            marginMs: resumed ? exitMs - resumed.timeMs : Infinity,
          });
        }
      }
    }
    out.push({
      slot: p.slot,
      frames: b - a,
      processed,
      inView: inView.filter(Boolean).length,
      needed: needed.filter(Boolean).length,
      pausedWhenIdle: idle ? idlePaused / idle : NaN,
      entries,
    });
  });
  return out;
}
