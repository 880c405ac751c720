// Registration from the robot's own passes, in the simulator: a 1 × N line (or 2 × 2 grid) of phones placed by tape,
// one phone late, a robot driving end to end through every overlap under the normal hand-off policy (phones paused
// and resumed). The hub's JointRegistration collects every frame; after each pass, once it says ready, its poses and
// lags are accepted into the Coordinator; the next pass measures the world error under every camera.
import type { Pose } from '@roundel/protocol';
import { robotPath, SimWorld, type SimTarget, type Vec2 } from '../sim/index.ts';
import { Coordinator } from './coordinator.ts';
import { JointRegistration, type JointResult } from './joint-registration.ts';
import { percentile, trueFloorPose } from './registration-harness.ts';

export interface PassRunOptions {
  rows?: number;
  cols?: number;
  /** Neighbouring footprints overlap by this many marker diameters (0.122 m). */
  overlapDiameters: number;
  speedMps: number;
  /** Slot → how late its frames show the world, ms. */
  lagsMs: Record<string, number>;
  maxYawDeg?: number;
  maxPositionM?: number;
  seed?: number;
  /** Passes (one end to end each) before giving up (default 6). */
  maxPasses?: number;
  fps?: number;
  noiseModel?: 'simple' | 'geometry';
  /** Robot acceleration and braking, m/s² (default 1). */
  accelMps2?: number;
  /** Robots (grids: a second one half a lap ahead; default 1). */
  robots?: number;
  /** Each pass runs this far to one side of the cameras' line, alternately (default 0.3 m). */
  weaveM?: number;
  /** The robots carry coded markers (ids from this one up; their headings tie the cameras' yaws), or plain roundels (default). */
  markerId?: number;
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
  /** Track ids published during the evaluated pass, and over the whole run (acceptance included). */
  trackIds: string[];
  allTrackIds: string[];
  /** Largest run of frames without a pose during the evaluated pass. */
  gapFrames: number;
  /** Every pose of the evaluated pass with its world error, m. */
  poses: (Pose & { errorM: number })[];
  refusals: string[];
}

const MARKER_D = 0.122;

export function runPasses(o: PassRunOptions): PassRunResult {
  const rows = o.rows ?? 1,
    cols = o.cols ?? 3,
    fps = o.fps ?? 30;
  // default sim camera: 640 px at f = 500 from 2 m → 2.56 m × 1.92 m footprint
  const spacing: [number, number] = [2.56 - o.overlapDiameters * MARKER_D, 1.92 - o.overlapDiameters * MARKER_D];
  const maxPasses = o.maxPasses ?? 6;
  // one pass: from the first camera's far side to the last camera's (and the next one back), a little to one side each
  // way; in a 2 × 2 grid each pass also crosses between the rows at its ends
  const x0 = -0.7,
    x1 = (cols - 1) * spacing[0] + 0.7,
    weaveM = o.weaveM ?? 0.3;
  const pts: Vec2[] = [];
  const passS: number[] = [0];
  if (rows === 1) {
    pts.push([x0, weaveM]);
    for (let p = 1; p <= maxPasses + 1; p++) {
      // pass p runs from one end to the other, alternately on either side of the cameras' line
      const y = (Math.floor((p - 1) / 2) % 2 ? -weaveM : weaveM) * (p % 2 ? 1 : -1);
      const from = p % 2 ? x0 : x1,
        to = p % 2 ? x1 : x0;
      pts.push([from, y], [to, y]);
    }
  } else {
    // a grid: each pass is a lap round the cameras' centres (through every edge overlap once), alternately inside and
    // outside the square by weaveM
    const sx = (cols - 1) * spacing[0],
      sy = (rows - 1) * spacing[1];
    for (let p = 1; p <= maxPasses + 1; p++) {
      const w = p % 2 ? -weaveM : weaveM;
      pts.push([-w, w], [sx + w, w], [sx + w, -sy - w], [-w, -sy - w]);
    }
    pts.push(pts[0]);
  }
  // a robot: stops at each waypoint (turns in place there), 1 m/s² up and down
  const { path, arriveS } = robotPath(pts, o.speedMps, o.accelMps2 ?? 1, 1);
  const ends = rows === 1 ? (i: number) => pts[i][0] !== pts[i - 1][0] : (i: number) => i % 4 === 0;
  for (let i = 1; i < pts.length; i++) if (ends(i)) passS.push(arriveS[i]);
  const lapS = passS[1] - 1;
  const code = (k: number) => (o.markerId === undefined ? {} : { id: o.markerId + k });
  const targets: SimTarget[] = [{ path, ...code(0) }];
  // a second robot half a lap ahead (grids only): it drives on the other side of the square
  if (rows > 1 && (o.robots ?? 1) > 1) targets.push({ path: (t: number) => path(t + lapS / 2), ...code(1) });
  const world = new SimWorld({
    rows,
    cols,
    spacingM: spacing,
    fps,
    seed: o.seed ?? 1,
    noiseModel: o.noiseModel ?? 'geometry',
    placementErrors: { maxYawDeg: o.maxYawDeg ?? 1.5, maxPositionM: o.maxPositionM ?? 0.05, seed: (o.seed ?? 1) + 100 },
    sceneLagMs: o.lagsMs,
    targets,
  });
  const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
  for (const c of world.cameras) coord.addCamera(c.slotId, c.model);
  const reg = new JointRegistration({ grid: world.grid() });
  let accepted: JointResult | null = null,
    passesToRegister: number | null = null,
    last: JointResult | null = null;
  let evalPass = -1;
  const evalPoses: (Pose & { errorM: number })[] = [];
  const allIds = new Set<string>();
  const handle = (r: ReturnType<Coordinator['tick']>, pass: number) => {
    for (const c of r.commands) world.apply(c.slot, c.message);
    for (const p of r.poses) allIds.add(p.targetId);
    if (pass !== evalPass) return;
    for (const p of r.poses) {
      const truths = world.truthInOriginFrame(p.timeMs ?? world.timeMs).filter((x): x is [number, number] => !!x);
      const e = Math.min(...truths.map((t) => Math.hypot(p.position[0] - t[0], p.position[1] - t[1])));
      if (Number.isFinite(e)) evalPoses.push({ ...p, errorM: e });
    }
  };
  // passes 1..maxPasses collect until ready; the pass after acceptance (or after the last one) is evaluated
  for (let pass = 1; pass <= maxPasses + 1; pass++) {
    const endMs = world.startTimeMs + passS[pass] * 1000;
    if (accepted || pass === maxPasses + 1) evalPass = pass;
    while (world.timeMs < endMs) {
      for (const m of world.step()) {
        if (m.message.type === 'detections') {
          handle(coord.onDetections(m.slotId, m.message, m.receiveTimeMs), pass);
          reg.observe(m.slotId, m.message, coord.clockOf(m.slotId).toHubTime(m.message.captureTimeMs));
        } else handle(coord.onStatus(m.slotId, m.message, m.receiveTimeMs), pass);
      }
      handle(coord.tick(world.timeMs), pass);
    }
    if (pass === evalPass) break;
    last = reg.progress();
    if (last.ready) {
      accepted = last;
      passesToRegister = pass;
      for (const c of last.cameras) {
        const cam = world.cameras.find((x) => x.slotId === c.slot)!;
        coord.setSlotPose(c.slot, c.worldFromCamera);
        coord.setCameraLag(cam.slotId, { ms: c.lagMs, stdMs: c.lagStdMs });
      }
    }
  }
  const result = accepted ?? last ?? reg.progress();
  const minLag = Math.min(...world.cameras.map((c) => o.lagsMs[c.slotId] ?? 0));
  const states = coord.cameraStates();
  const errors = result.cameras.map((c) => {
    const t = trueFloorPose(world, c.slot);
    const cam = world.cameras.find((x) => x.slotId === c.slot)!;
    const applied = states.find((s) => s.slot === cam.slotId)?.lag;
    const trueLag = (o.lagsMs[c.slot] ?? 0) - minLag;
    return {
      slot: c.slot,
      yawDeg: (Math.atan2(Math.sin(c.pose.theta - t.theta), Math.cos(c.pose.theta - t.theta)) * 180) / Math.PI,
      posM: Math.hypot(c.pose.tx - t.tx, c.pose.ty - t.ty),
      lagMs: c.lagMs - trueLag,
      appliedLagMs: applied ? applied.ms - trueLag : null,
    };
  });
  const stats = (xs: number[]) => ({ n: xs.length, median: percentile(xs, 50), p99: percentile(xs, 99) });
  const bySlot: Record<string, number[]> = {};
  for (const p of evalPoses) for (const c of p.cameras ?? []) (bySlot[c] ??= []).push(p.errorM);
  const times = evalPoses.map((p) => p.timeMs!).sort((a, b) => a - b);
  let gap = 0;
  for (let i = 1; i < times.length; i++) gap = Math.max(gap, Math.round(((times[i] - times[i - 1]) * fps) / 1000) - 1);
  return {
    passesToRegister,
    result,
    errors,
    world: Object.fromEntries(Object.entries(bySlot).map(([k, v]) => [k, stats(v)])),
    all: stats(evalPoses.map((p) => p.errorM)),
    trackIds: [...new Set(evalPoses.map((p) => p.targetId))],
    allTrackIds: [...allIds],
    gapFrames: gap,
    poses: evalPoses,
    refusals: result.refusals,
  };
}
