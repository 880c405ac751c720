// Registration from the robot's own passes, in the simulator: a 1 × N line (or 2 × 2 grid) of phones placed by tape,
// one phone late, a robot driving end to end through every overlap under the normal hand-off policy (phones paused
// and resumed). The hub's JointRegistration collects every frame; after each pass, once it says ready, its poses and
// lags are accepted into the Coordinator; the next pass measures the world error under every camera.
import type { Pose } from '@roundel/protocol';
import { SimWorld, waypointsPath, type Vec2 } from '../sim/index.ts';
import { Coordinator } from './coordinator.ts';
import { JointRegistration, type JointResult } from './joint-registration.ts';
import { percentile, trueFloorPose } from './registration-harness.ts';

export interface PassRunOptions {
  rows?: number; cols?: number;
  /** Neighbouring footprints overlap by this many marker diameters (0.122 m). */
  overlapDiameters: number;
  speedMps: number;
  /** Slot → how late its frames show the world, ms. */
  lagsMs: Record<string, number>;
  maxYawDeg?: number; maxPositionM?: number;
  seed?: number;
  /** Passes (one end to end each) before giving up (default 6). */
  maxPasses?: number;
  fps?: number;
  noiseModel?: 'simple' | 'geometry';
  /** Each pass runs this far to one side of the cameras' line, alternately (default 0.3 m). */
  weaveM?: number;
}

export interface PassRunResult {
  /** Passes driven before the registration was ready (null: not within maxPasses). */
  passesToRegister: number | null;
  /** The accepted result (or the last one). */
  result: JointResult;
  /** Registration against the true placement, per slot: yaw (deg), position (m), lag (ms, registration and coordinator). */
  errors: { slot: string; yawDeg: number; posM: number; lagMs: number; appliedLagMs: number | null }[];
  /** World error of the pass after acceptance (or of the last pass), per camera that published, m. */
  world: Record<string, { n: number; median: number; p99: number }>;
  all: { n: number; median: number; p99: number };
  trackIds: string[];
  /** Largest run of frames without a pose during the evaluated pass. */
  gapFrames: number;
  refusals: string[];
}

const MARKER_D = 0.122;

export function runPasses(o: PassRunOptions): PassRunResult {
  const rows = o.rows ?? 1, cols = o.cols ?? 3, fps = o.fps ?? 30;
  // default sim camera: 640 px at f = 500 from 2 m → 2.56 m × 1.92 m footprint
  const spacing: [number, number] = [2.56 - o.overlapDiameters * MARKER_D, 1.92 - o.overlapDiameters * MARKER_D];
  const maxPasses = o.maxPasses ?? 6;
  // one pass: from the first camera's far side to the last camera's (and the next one back), a little to one side each
  // way; in a 2 × 2 grid each pass also crosses between the rows at its ends
  const x0 = -0.7, x1 = (cols - 1) * spacing[0] + 0.7, weaveM = o.weaveM ?? 0.3;
  const pts: Vec2[] = [[x0, weaveM]];
  for (let p = 1; p <= maxPasses + 1; p++) {
    // pass p runs from one end to the other on its own line (rows alternate in a grid, sides of the row alternate)
    const row = rows > 1 ? Math.floor((p - 1) / 2) % rows : 0;
    const y = -row * spacing[1] + (Math.floor((p - 1) / 2) % 2 ? -weaveM : weaveM) * (p % 2 ? 1 : -1);
    const from = p % 2 ? x0 : x1, to = p % 2 ? x1 : x0;
    pts.push([from, y], [to, y]);
  }
  const passS: number[] = [0];
  let acc = 0;
  for (let i = 1; i < pts.length; i++) {
    acc += Math.hypot(pts[i][0] - pts[i - 1][0], pts[i][1] - pts[i - 1][1]) / o.speedMps;
    if (pts[i][0] !== pts[i - 1][0]) passS.push(acc + 1);
  }
  const world = new SimWorld({
    rows, cols, spacingM: spacing, fps, seed: o.seed ?? 1, noiseModel: o.noiseModel ?? 'geometry',
    placementErrors: { maxYawDeg: o.maxYawDeg ?? 1.5, maxPositionM: o.maxPositionM ?? 0.05, seed: (o.seed ?? 1) + 100 },
    sceneLagMs: o.lagsMs, targets: [{ path: waypointsPath(pts, o.speedMps, 1) }],
  });
  const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
  for (const c of world.cameras) coord.addCamera(c.cameraId, c.slotId, c.model);
  const reg = new JointRegistration({ grid: world.grid() });
  let accepted: JointResult | null = null, passesToRegister: number | null = null, last: JointResult | null = null;
  let evalPass = -1;
  const evalPoses: (Pose & { errorM: number })[] = [];
  const handle = (r: ReturnType<Coordinator['tick']>, pass: number) => {
    for (const c of r.commands) world.apply(c.cameraId, c.message);
    if (pass !== evalPass) return;
    for (const p of r.poses) {
      const truth = world.truthInOriginFrame(p.timeMs ?? world.timeMs)[0];
      if (truth) evalPoses.push({ ...p, errorM: Math.hypot(p.position[0] - truth[0], p.position[1] - truth[1]) });
      if (truth && process.env.PASS_DEBUG) console.log(p.cameras?.join('+'), (p.timeMs! - world.startTimeMs).toFixed(0), p.position[0].toFixed(4), truth[0].toFixed(4), ((p.position[0] - truth[0]) * 1000).toFixed(1), ((p.position[1] - truth[1]) * 1000).toFixed(1), p.velocity[0].toFixed(3));
    }
  };
  for (let pass = 1; pass <= maxPasses + 1; pass++) {
    const endMs = world.startTimeMs + passS[pass] * 1000;
    if (pass === maxPasses + 1 && accepted) break;
    if (pass === maxPasses + 1 || (accepted && evalPass < 0)) evalPass = pass;
    while (world.timeMs < endMs) {
      for (const m of world.step()) {
        if (m.message.type === 'detections') {
          handle(coord.onDetections(m.cameraId, m.message, m.receiveTimeMs), pass);
          reg.observe(m.slotId, m.message, coord.clockOf(m.cameraId).toHubTime(m.message.captureTimeMs));
        } else handle(coord.onStatus(m.cameraId, m.message, m.receiveTimeMs), pass);
      }
      handle(coord.tick(world.timeMs), pass);
    }
    if (pass === evalPass) break;
    if (!accepted) {
      last = reg.progress();
      if (last.ready) {
        accepted = last;
        passesToRegister = pass;
        for (const c of last.cameras) {
          const cam = world.cameras.find((x) => x.slotId === c.slot)!;
          coord.setSlotPose(c.slot, c.worldFromCamera);
          coord.setCameraLag(cam.cameraId, { ms: c.lagMs, stdMs: c.lagStdMs });
        }
      } else if (pass === maxPasses) evalPass = pass + 1;
    }
  }
  const result = accepted ?? last ?? reg.progress();
  const minLag = Math.min(...world.cameras.map((c) => o.lagsMs[c.slotId] ?? 0));
  const states = coord.cameraStates();
  const errors = result.cameras.map((c) => {
    const t = trueFloorPose(world, c.slot);
    const cam = world.cameras.find((x) => x.slotId === c.slot)!;
    const applied = states.find((s) => s.deviceId === cam.cameraId)?.lag;
    const trueLag = (o.lagsMs[c.slot] ?? 0) - minLag;
    return {
      slot: c.slot, yawDeg: (Math.atan2(Math.sin(c.pose.theta - t.theta), Math.cos(c.pose.theta - t.theta)) * 180) / Math.PI,
      posM: Math.hypot(c.pose.tx - t.tx, c.pose.ty - t.ty), lagMs: c.lagMs - trueLag, appliedLagMs: applied ? applied.ms - trueLag : null,
    };
  });
  const stats = (xs: number[]) => ({ n: xs.length, median: percentile(xs, 50), p99: percentile(xs, 99) });
  const bySlot: Record<string, number[]> = {};
  for (const p of evalPoses) for (const c of p.cameras ?? []) (bySlot[c] ??= []).push(p.errorM);
  const times = evalPoses.map((p) => p.timeMs!).sort((a, b) => a - b);
  let gap = 0;
  for (let i = 1; i < times.length; i++) gap = Math.max(gap, Math.round((times[i] - times[i - 1]) * fps / 1000) - 1);
  return {
    passesToRegister, result, errors, world: Object.fromEntries(Object.entries(bySlot).map(([k, v]) => [k, stats(v)])),
    all: stats(evalPoses.map((p) => p.errorM)), trackIds: [...new Set(evalPoses.map((p) => p.targetId))], gapFrames: gap, refusals: result.refusals,
  };
}
