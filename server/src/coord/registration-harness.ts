// Test/bench harness for automatic registration: a SimWorld with placement errors, a Coordinator and a Registration,
// driven frame by frame without sockets; world errors of the published track against the truth in the hub's frame.
import type { Detections, Pose } from '@roundel/protocol';
import { type Path, SimWorld, type SimOptions, waypointsDurationS, waypointsPath, type Vec2 } from '../sim/index.ts';
import { Coordinator } from './coordinator.ts';
import { type FloorPose, Registration, type RegistrationOptions } from './registration.ts';

/** Zigzag across a vertical overlap strip (cameras side by side): x alternates cx ± halfX while y runs over cy ± halfY. */
export function zigzagAcrossX(cx: number, cy: number, halfY: number, halfX = 0.1, legs = 6): Vec2[] {
  const pts: Vec2[] = [];
  for (let i = 0; i <= legs; i++) pts.push([cx + (i % 2 ? halfX : -halfX), cy - halfY + (2 * halfY * i) / legs]);
  return pts;
}

/** Zigzag across a horizontal overlap strip (cameras one above the other). */
export function zigzagAcrossY(cx: number, cy: number, halfX: number, halfY = 0.09, legs = 6): Vec2[] {
  const pts: Vec2[] = [];
  for (let i = 0; i <= legs; i++) pts.push([cx - halfX + (2 * halfX * i) / legs, cy + (i % 2 ? halfY : -halfY)]);
  return pts;
}

/** Waypoints there and back, repeated forever. */
export function loopPath(points: Vec2[], speedMps: number): { path: Path; periodS: number } {
  const all = [...points, ...[...points].reverse().slice(1)];
  const base = waypointsPath(all, speedMps);
  const periodS = waypointsDurationS(all, speedMps);
  return { path: (t) => base(((t % periodS) + periodS) % periodS), periodS };
}

/** Wanding path through every overlap of a 1 × N line (default spacing 2.2 m). */
export function lineWandPoints(cols: number, spacingX = 2.2): Vec2[] {
  const pts: Vec2[] = [[0, 0]];
  for (let c = 0; c + 1 < cols; c++) pts.push(...zigzagAcrossX((c + 0.5) * spacingX, 0, 0.7), [(c + 1) * spacingX, 0]);
  return pts;
}

/** Wanding path through every overlap of a 2 × 2 grid (spacing 2.2 × 1.6 m), the four-camera corner included. */
export function grid2x2WandPoints(sx = 2.2, sy = 1.6): Vec2[] {
  return [
    [0, 0],
    ...zigzagAcrossX(sx / 2, 0, 0.55),
    [sx, 0],
    ...zigzagAcrossY(sx, -sy / 2, 0.8),
    [sx, -sy],
    ...zigzagAcrossX(sx / 2, -sy, 0.55).reverse(),
    [0, -sy],
    ...zigzagAcrossY(0, -sy / 2, 0.8).reverse(),
    // The corner all four see: a small zigzag.
    [sx / 2 - 0.09, -sy / 2 + 0.07],
    [sx / 2 + 0.09, -sy / 2 + 0.07],
    [sx / 2 - 0.09, -sy / 2],
    [sx / 2 + 0.09, -sy / 2],
    [sx / 2 - 0.09, -sy / 2 - 0.07],
    [sx / 2 + 0.09, -sy / 2 - 0.07],
  ];
}

export interface WandRun {
  world: SimWorld;
  coord: Coordinator;
  reg: Registration;
  /** Published poses with their world error in the floor plane, m. */
  poses: (Pose & { errorM: number })[];
}

/** Hub-frame truth of a camera's floor pose (origin camera fixed at its nominal pose). */
export function trueFloorPose(world: SimWorld, slotId: string, originSlot = 'r0c0'): FloorPose {
  const o = world.cameras.find((c) => c.slotId === originSlot)!;
  const cam = world.cameras.find((c) => c.slotId === slotId)!;
  const c = Math.cos(o.yawRad),
    s = Math.sin(o.yawRad);
  const dx = cam.positionM[0] - o.positionM[0],
    dy = cam.positionM[1] - o.positionM[1];
  const theta = cam.yawRad - o.yawRad;
  return {
    theta: Math.atan2(Math.sin(theta), Math.cos(theta)),
    tx: c * dx + s * dy + o.nominalPositionM[0],
    ty: -s * dx + c * dy + o.nominalPositionM[1],
  };
}

export interface DriveRegistrationOptions {
  frames: number;
  /** Feed detections to the registration (default true). */
  collect?: boolean;
  /** Keep every camera running (registration mode; default true): pause commands are not applied. */
  keepRunning?: boolean;
  /** Rewrites a message before the registration sees it (outlier injection). */
  corrupt?: (slotId: string, msg: Detections) => Detections;
}

/** Drives `frames` frames; returns the poses published in them with their errors. */
export function driveRegistration(run: Omit<WandRun, 'poses'>, o: DriveRegistrationOptions): (Pose & { errorM: number })[] {
  const { world, coord, reg } = run;
  const out: (Pose & { errorM: number })[] = [];
  const handle = (r: ReturnType<Coordinator['tick']>) => {
    for (const c of r.commands) if (!(o.keepRunning ?? true) || c.message.type === 'resume') world.apply(c.slot, c.message);
    for (const p of r.poses) {
      const truth = world.truthInOriginFrame(p.timeMs ?? world.timeMs)[0];
      if (truth) out.push({ ...p, errorM: Math.hypot(p.position[0] - truth[0], p.position[1] - truth[1]) });
    }
  };
  for (let f = 0; f < o.frames; f++) {
    for (const m of world.step()) {
      if (m.message.type === 'detections') {
        handle(coord.onDetections(m.slotId, m.message, m.receiveTimeMs));
        if (o.collect ?? true) {
          const msg = o.corrupt ? o.corrupt(m.slotId, m.message) : m.message;
          reg.observe(m.slotId, msg, coord.clockOf(m.slotId).toHubTime(m.message.captureTimeMs));
        }
      } else handle(coord.onStatus(m.slotId, m.message, m.receiveTimeMs));
    }
    handle(coord.tick(world.timeMs));
  }
  return out;
}

export function setupWand(sim: SimOptions, regOptions: Partial<RegistrationOptions> = {}): Omit<WandRun, 'poses'> {
  const world = new SimWorld(sim);
  const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
  for (const c of world.cameras) coord.addCamera(c.slotId, c.model);
  const reg = new Registration({ grid: world.grid(), now: () => world.timeMs, ...regOptions });
  return { world, coord, reg };
}

export function percentile(xs: number[], p: number): number {
  if (!xs.length) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.max(0, Math.ceil((p / 100) * s.length) - 1))];
}
