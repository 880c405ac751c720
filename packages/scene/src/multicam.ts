// Multi-camera scenes for end-to-end runs: a rig of downward-looking cameras (a line of K or a rows × cols grid) above a
// floor, with seeded unknown placement errors, markers driven along robot-like trajectories, and per camera a .y4m video
// (frame index stamped into the chroma plane) plus the world truth of every frame as JSON.
import { createHash } from 'node:crypto';
import { closeSync, existsSync, mkdirSync, openSync, renameSync, writeFileSync, writeSync } from 'node:fs';
import { join } from 'node:path';
import { makeCamera, projectPoint, validateCamera } from './camera.ts';
import { y4mHeader } from './io.ts';
import { createRng } from './random.ts';
import { renderScene } from './render.ts';
import type { CameraModel, ScenePlanar, Vec2, Vec3 } from './types.ts';

// ---------------------------------------------------------------- rig

export interface RigOptions {
  /** Rows and columns of the camera grid; a line of K cameras is rows 1, cols K. */
  rows: number;
  cols: number;
  /** Image size, px (default 640 × 480) and horizontal field of view, degrees (default 60, the camera app's uncalibrated model). */
  width?: number;
  height?: number;
  hfovDeg?: number;
  /** Full camera model instead of width/height/hfov (distortion allowed). */
  model?: CameraModel;
  /** Camera height above the floor, m (default 1.5). */
  heightM?: number;
  /** Fraction of the footprint shared with each neighbour (default 0.25); ignored where spacingM is given. */
  overlapFraction?: number;
  /** Distance between neighbouring cameras [x, y], m (default from overlapFraction). */
  spacingM?: [number, number];
  /** Unknown placement errors: yaw uniform in ±maxYawDeg (default 1), floor offset uniform in a disc of maxPositionM (default 0.01). */
  placementErrors?: { maxYawDeg?: number; maxPositionM?: number; seed?: number } | false;
}

export interface RigCamera {
  slot: string;
  row: number;
  col: number;
  model: CameraModel;
  /** Where the hub's grid puts the camera centre (world, m): (col·sx, −row·sy, height). */
  nominalM: Vec3;
  /** Where it really is (world, m), and its real yaw about the vertical, rad (0 = image u along world x, image v along world −y). */
  positionM: Vec3;
  yawRad: number;
  /** The placement error: yaw (deg) and floor offset (m). */
  error: { yawDeg: number; dxM: number; dyM: number };
}

export interface Rig {
  rows: number;
  cols: number;
  heightM: number;
  spacingM: [number, number];
  /** Floor area each camera sees, m (at the nominal height). */
  footprintM: [number, number];
  cameras: RigCamera[];
}

/** A grid of downward-looking cameras with overlapping views and seeded placement errors. */
export function makeRig(o: RigOptions): Rig {
  for (const k of ['rows', 'cols'] as const)
    if (!Number.isInteger(o[k]) || o[k] < 1 || o[k] > 16) throw new Error(`rig: ${k} must be an integer in [1, 16], got ${o[k]}`);
  const heightM = o.heightM ?? 1.5;
  if (!(heightM > 0.2 && heightM < 20)) throw new Error(`rig: heightM must be in (0.2, 20) m, got ${heightM}`);
  const model = o.model ? validateCamera(o.model) : makeCamera(o.width ?? 640, o.height ?? 480, { hfovDeg: o.hfovDeg ?? 60 });
  const footprintM: [number, number] = [(model.width * heightM) / model.fx, (model.height * heightM) / model.fy];
  const ov = o.overlapFraction ?? 0.25;
  if (!(ov > 0 && ov < 0.8)) throw new Error(`rig: overlapFraction must be in (0, 0.8), got ${ov}`);
  const spacingM: [number, number] = o.spacingM ?? [round3(footprintM[0] * (1 - ov)), round3(footprintM[1] * (1 - ov))];
  if (!(spacingM[0] > 0 && spacingM[1] > 0)) throw new Error(`rig: spacingM must be positive, got ${spacingM}`);
  const pe = o.placementErrors === false ? { maxYawDeg: 0, maxPositionM: 0 } : (o.placementErrors ?? {});
  const maxYaw = pe.maxYawDeg ?? 1,
    maxPos = pe.maxPositionM ?? 0.01;
  if (!(maxYaw >= 0 && maxYaw <= 10)) throw new Error(`rig: placementErrors.maxYawDeg must be in [0, 10], got ${maxYaw}`);
  if (!(maxPos >= 0 && maxPos <= 0.2)) throw new Error(`rig: placementErrors.maxPositionM must be in [0, 0.2] m, got ${maxPos}`);
  const rng = createRng((('seed' in pe ? pe.seed : undefined) ?? 1) * 7919 + 13);
  const cameras: RigCamera[] = [];
  for (let r = 0; r < o.rows; r++)
    for (let c = 0; c < o.cols; c++) {
      const yawDeg = rng.uniform(-maxYaw, maxYaw);
      const rad = maxPos * Math.sqrt(rng.uniform(0, 1)),
        dir = rng.uniform(0, 2 * Math.PI);
      const error = { yawDeg, dxM: rad * Math.cos(dir), dyM: rad * Math.sin(dir) };
      const nominalM: Vec3 = [c * spacingM[0], -r * spacingM[1], heightM];
      cameras.push({
        slot: `r${r}c${c}`,
        row: r,
        col: c,
        model,
        nominalM,
        positionM: [nominalM[0] + error.dxM, nominalM[1] + error.dyM, heightM],
        yawRad: (yawDeg * Math.PI) / 180,
        error,
      });
    }
  return { rows: o.rows, cols: o.cols, heightM, spacingM, footprintM, cameras };
}

const round3 = (x: number) => Math.round(x * 1000) / 1000;

/** `world ← camera` rotation (row-major) of a downward camera with yaw: Rz(yaw) · diag(1, −1, −1). */
export function worldFromCameraR(yawRad: number): number[] {
  const c = Math.cos(yawRad),
    s = Math.sin(yawRad);
  return [c, s, 0, s, -c, 0, 0, 0, -1];
}

/** A world point in a rig camera's optical frame (x right, y down, z forward). */
export function worldToCamera(cam: RigCamera, p: Vec3): Vec3 {
  const R = worldFromCameraR(cam.yawRad);
  const d = [p[0] - cam.positionM[0], p[1] - cam.positionM[1], p[2] - cam.positionM[2]];
  return [R[0] * d[0] + R[3] * d[1] + R[6] * d[2], R[1] * d[0] + R[4] * d[1] + R[7] * d[2], R[2] * d[0] + R[5] * d[1] + R[8] * d[2]];
}

/**
 * The hub's world frame is the origin camera's floor frame (x = its image u, y = its image −v) placed at the origin slot's
 * nominal position: a world point in that frame, the frame the hub's poses and registrations are in.
 */
export function toOriginFrame(rig: Rig, p: Vec2, originSlot = 'r0c0'): Vec2 {
  const o = rig.cameras.find((c) => c.slot === originSlot);
  if (!o) throw new Error(`rig: no camera in ${originSlot}`);
  const c = Math.cos(o.yawRad),
    s = Math.sin(o.yawRad);
  const dx = p[0] - o.positionM[0],
    dy = p[1] - o.positionM[1];
  return [c * dx + s * dy + o.nominalM[0], -s * dx + c * dy + o.nominalM[1]];
}

/** A camera's true floor pose in the hub's frame: p_hub = R(theta)·q + t for q in the camera's floor frame (what registration recovers). */
export function trueFloorPoseInOriginFrame(rig: Rig, slot: string, originSlot = 'r0c0'): { theta: number; tx: number; ty: number } {
  const cam = rig.cameras.find((c) => c.slot === slot);
  const o = rig.cameras.find((c) => c.slot === originSlot);
  if (!cam || !o) throw new Error(`rig: no camera in ${cam ? originSlot : slot}`);
  const [tx, ty] = toOriginFrame(rig, [cam.positionM[0], cam.positionM[1]], originSlot);
  const th = cam.yawRad - o.yawRad;
  return { theta: Math.atan2(Math.sin(th), Math.cos(th)), tx, ty };
}

// ---------------------------------------------------------------- robot-like trajectories

/** One leg: drive (turning in place first) to `to` at up to `speedMps`, then wait `holdS`. */
export interface Leg {
  to: Vec2;
  speedMps?: number;
  holdS?: number;
}

export interface TrajectoryOptions {
  start: Vec2;
  legs: Leg[];
  /** Default cruise speed, m/s (0.2), acceleration, m/s² (0.5), turn rate, rad/s (π/2: 90°/s). */
  speedMps?: number;
  accelMps2?: number;
  turnRateRadps?: number;
  /** Seconds standing at the start (default 0). */
  startHoldS?: number;
  /** Initial heading, rad (default: toward the first leg). */
  headingRad?: number;
  /** Turn in place toward each waypoint (a robot, default) or keep the heading (a marker carried by hand). */
  turnInPlace?: boolean;
}

/** Anything that moves a marker: pose as a function of scene seconds. */
export interface Motion {
  readonly durationS: number;
  at(tS: number): TrajectorySample;
}

export interface TrajectorySample {
  x: number;
  y: number;
  headingRad: number;
  speedMps: number;
}

interface Seg {
  t0: number;
  t1: number;
  kind: 'hold' | 'turn' | 'move';
  from: Vec2;
  to: Vec2;
  h0: number;
  h1: number;
  len: number;
  vmax: number;
  acc: number;
}

/**
 * A differential-drive robot: stands, turns in place toward the next waypoint, drives there on a trapezoidal speed
 * profile (accelerates, cruises, brakes to a stop), optionally waits. Positions in world metres, time in seconds.
 */
export class Trajectory implements Motion {
  readonly durationS: number;
  private readonly segs: Seg[] = [];

  constructor(o: TrajectoryOptions) {
    const speed = o.speedMps ?? 0.2,
      acc = o.accelMps2 ?? 0.5,
      turn = o.turnRateRadps ?? Math.PI / 2;
    if (!(speed > 0 && speed <= 5)) throw new Error(`trajectory: speedMps must be in (0, 5] m/s, got ${speed}`);
    if (!(acc > 0)) throw new Error(`trajectory: accelMps2 must be > 0, got ${acc}`);
    if (!(turn > 0)) throw new Error(`trajectory: turnRateRadps must be > 0, got ${turn}`);
    let t = 0;
    let p: Vec2 = [...o.start];
    const firstTo = o.legs.find((l) => Math.hypot(l.to[0] - p[0], l.to[1] - p[1]) > 1e-9)?.to;
    let h = o.headingRad ?? (firstTo ? Math.atan2(firstTo[1] - p[1], firstTo[0] - p[0]) : 0);
    const push = (s: Omit<Seg, 't0' | 't1'>, dur: number) => {
      this.segs.push({ ...s, t0: t, t1: t + dur });
      t += dur;
    };
    if (o.startHoldS) push({ kind: 'hold', from: p, to: p, h0: h, h1: h, len: 0, vmax: 0, acc }, o.startHoldS);
    o.legs.forEach((leg, i) => {
      if (!leg.to.every(Number.isFinite)) throw new Error(`trajectory: legs[${i}].to must be two finite numbers`);
      const v = leg.speedMps ?? speed;
      if (!(v > 0 && v <= 5)) throw new Error(`trajectory: legs[${i}].speedMps must be in (0, 5] m/s, got ${v}`);
      const len = Math.hypot(leg.to[0] - p[0], leg.to[1] - p[1]);
      if (len > 1e-9) {
        const target = Math.atan2(leg.to[1] - p[1], leg.to[0] - p[0]);
        const dh = Math.atan2(Math.sin(target - h), Math.cos(target - h));
        if (Math.abs(dh) > 1e-6 && (o.turnInPlace ?? true))
          push({ kind: 'turn', from: p, to: p, h0: h, h1: h + dh, len: 0, vmax: 0, acc }, Math.abs(dh) / turn);
        if (o.turnInPlace ?? true) h += dh;
        // trapezoid (or triangle when the leg is too short to reach v)
        const vmax = Math.min(v, Math.sqrt(acc * len));
        const dur = len / vmax + vmax / acc;
        push({ kind: 'move', from: p, to: [...leg.to], h0: h, h1: h, len, vmax, acc }, dur);
        p = [...leg.to];
      }
      if (leg.holdS) push({ kind: 'hold', from: p, to: p, h0: h, h1: h, len: 0, vmax: 0, acc }, leg.holdS);
    });
    if (!this.segs.length) push({ kind: 'hold', from: p, to: p, h0: h, h1: h, len: 0, vmax: 0, acc }, 0);
    this.durationS = t;
  }

  /** Pose at time tS (clamped to [0, durationS]). */
  at(tS: number): TrajectorySample {
    const t = Math.min(Math.max(tS, 0), this.durationS);
    let s = this.segs[this.segs.length - 1];
    for (const x of this.segs)
      if (t < x.t1) {
        s = x;
        break;
      }
    const dt = Math.min(t - s.t0, s.t1 - s.t0);
    if (s.kind === 'hold') return { x: s.from[0], y: s.from[1], headingRad: s.h1, speedMps: 0 };
    if (s.kind === 'turn') {
      const f = s.t1 > s.t0 ? dt / (s.t1 - s.t0) : 1;
      return { x: s.from[0], y: s.from[1], headingRad: s.h0 + f * (s.h1 - s.h0), speedMps: 0 };
    }
    const ta = s.vmax / s.acc,
      T = s.t1 - s.t0;
    let d: number, v: number;
    if (dt < ta) {
      d = 0.5 * s.acc * dt * dt;
      v = s.acc * dt;
    } else if (dt < T - ta) {
      d = 0.5 * s.vmax * ta + s.vmax * (dt - ta);
      v = s.vmax;
    } else {
      const r = T - dt;
      d = s.len - 0.5 * s.acc * r * r;
      v = s.acc * r;
    }
    const f = Math.min(1, d / s.len);
    return { x: s.from[0] + f * (s.to[0] - s.from[0]), y: s.from[1] + f * (s.to[1] - s.from[1]), headingRad: s.h0, speedMps: v };
  }
}

// ---------------------------------------------------------------- scenes

export interface SceneTarget {
  trajectory: Motion;
  /** Scene seconds [from, to) during which the marker is on the floor (default always). */
  visibleS?: [number, number];
}

export interface Phase {
  name: string;
  fromS: number;
  toS: number;
}

export interface MultiCamScene {
  name: string;
  rig: Rig;
  fps: number;
  frames: number;
  targets: SceneTarget[];
  /** Named time spans of the video, e.g. 'wand' and 'crossing'. */
  phases: Phase[];
  /** Marker outer / inner diameter, m (0.122 / 0.050) and its height above the floor, m (0). */
  outerDiameterM: number;
  innerDiameterM: number;
  markerHeightM: number;
  /** Render settings: read noise (grey levels), supersampling, background grey. */
  noiseSigma: number;
  supersample: number;
  background: number;
  seed: number;
  /**
   * Per slot: its video shows the world this many seconds before the frame it is stamped with (a phone whose capture
   * pipeline is late against its timestamps). The truth (`sceneTruth`, the stamps) stays on time.
   */
  videoLagS?: Record<string, number>;
}

export interface SceneOptions {
  fps?: number;
  /** Placement-error seed (and noise seed). */
  seed?: number;
  rig?: Partial<RigOptions>;
  /** Cruise speed of the robot in the crossing phase, m/s (default 0.2). */
  speedMps?: number;
  /** Per slot, seconds its video runs late against its frame stamps (see MultiCamScene.videoLagS). */
  videoLagS?: Record<string, number>;
  /**
   * lineScene: register from the robot's passes instead of a wand: the 'wand' phase is `passes` end-to-end drives
   * (alternately on either side of the line) and 'crossing' one more; the robot accelerates at 1 m/s².
   */
  passes?: number;
  noiseSigma?: number;
  supersample?: number;
}

/**
 * Stop-and-go wand through the overlap of two cameras: hold still at each corner of a zigzag spread over the overlap
 * and move briskly between them, so most observation pairs are of a still marker (immune to timing errors between
 * the cameras; the registration's outlier rejection drops the moving ones that disagree).
 */
function wandLegs(centre: Vec2, acrossX: boolean, halfAcross: number, halfAlong: number, holdS: number, n = 5): Leg[] {
  const legs: Leg[] = [];
  for (let i = 0; i < n; i++) {
    const along = -halfAlong + (2 * halfAlong * i) / (n - 1);
    const across = i % 2 ? halfAcross : -halfAcross;
    legs.push({
      to: acrossX ? [centre[0] + across, centre[1] + along] : [centre[0] + along, centre[1] + across],
      speedMps: WAND_SPEED_MPS,
      holdS,
    });
  }
  // and back over the same spots (a there-and-back wand cancels any timing bias between the two cameras)
  for (let i = n - 2; i >= 0; i--) legs.push({ ...legs[i] });
  return legs;
}

/**
 * The wand: held still 2 s at each spot and moved briskly between spots (0.6 m/s, 1.5 m/s²), so that well over half of
 * every overlap's observation pairs are of a still marker.
 */
const WAND_HOLD_S = 2,
  WAND_SPEED_MPS = 0.6,
  WAND_ACCEL_MPS2 = 1.5;

/** Seconds the markers stand still after the crossing, so the phones' videos do not loop while the run is evaluated. */
const TAIL_S = 3;

function checkFps(fps: number): number {
  if (!(fps >= 1 && fps <= 60)) throw new Error(`scene: fps must be in [1, 60], got ${fps}`);
  return fps;
}

/** A scene from its parts (phases must cover the video; its length is the latest phase end). */
export function customScene(name: string, rig: Rig, targets: SceneTarget[], phases: Phase[], o: SceneOptions = {}): MultiCamScene {
  if (!/^[A-Za-z0-9_-]{1,40}$/.test(name))
    throw new Error(`scene: name must be 1-40 letters, digits, '-' or '_', got ${JSON.stringify(name)}`);
  if (!phases.length) throw new Error('scene: phases must not be empty');
  return baseScene(name, rig, o, targets, phases);
}

function baseScene(name: string, rig: Rig, o: SceneOptions, targets: SceneTarget[], phases: Phase[]): MultiCamScene {
  const fps = checkFps(o.fps ?? 15);
  const durationS = Math.max(...phases.map((p) => p.toS));
  for (const [slot, lag] of Object.entries(o.videoLagS ?? {})) {
    if (!rig.cameras.some((c) => c.slot === slot))
      throw new Error(`scene: videoLagS key ${JSON.stringify(slot)} is not a camera of the rig`);
    if (!(lag >= 0 && lag <= 2)) throw new Error(`scene: videoLagS.${slot} must be in [0, 2] s, got ${lag}`);
  }
  return {
    name,
    rig,
    fps,
    frames: Math.ceil(durationS * fps),
    targets,
    phases,
    outerDiameterM: 0.122,
    innerDiameterM: 0.05,
    markerHeightM: 0,
    noiseSigma: o.noiseSigma ?? 1.5,
    supersample: o.supersample ?? 4,
    background: 110,
    seed: o.seed ?? 1,
    ...(o.videoLagS && Object.keys(o.videoLagS).length ? { videoLagS: { ...o.videoLagS } } : {}),
  };
}

/** The stop-and-go wand through every overlap of a line rig (1 × K), starting with a 2 s hold under the first camera. */
export function lineWand(rig: Rig): Trajectory {
  const [sx] = rig.spacingM,
    [fw, fh] = rig.footprintM;
  const legs: Leg[] = [];
  for (let c = 0; c + 1 < rig.cols; c++) legs.push(...wandLegs([(c + 0.5) * sx, 0], true, (fw - sx) * 0.22, fh * 0.3, WAND_HOLD_S, 3));
  return new Trajectory({ start: [0, 0], startHoldS: 2, legs, speedMps: WAND_SPEED_MPS, accelMps2: WAND_ACCEL_MPS2, turnInPlace: false });
}

/** Stands at each point for `dwellS` in turn (a marker put down at surveyed spots). */
export function stepsMotion(points: Vec2[], dwellS: number): Motion {
  if (!points.length || !(dwellS > 0)) throw new Error('stepsMotion: needs at least one point and dwellS > 0');
  return {
    durationS: points.length * dwellS,
    at: (t) => {
      const p = points[Math.min(points.length - 1, Math.max(0, Math.floor(t / dwellS)))];
      return { x: p[0], y: p[1], headingRad: 0, speedMps: 0 };
    },
  };
}

/**
 * A line of K cameras (default 3): a pre-roll under the first camera, a stop-and-go wand through every overlap, then a
 * robot that drives to the far end and back to where it started, weaving a little across the line.
 */
export function lineScene(o: SceneOptions & { cameras?: number } = {}): MultiCamScene {
  const K = o.cameras ?? 3;
  if (!Number.isInteger(K) || K < 2 || K > 8) throw new Error(`lineScene: cameras must be an integer in [2, 8], got ${K}`);
  const rig = makeRig({ rows: 1, cols: K, ...o.rig, placementErrors: o.rig?.placementErrors ?? { seed: o.seed ?? 1 } });
  const [sx] = rig.spacingM,
    [fw, fh] = rig.footprintM;
  const v = o.speedMps ?? 0.3;
  if (o.passes !== undefined) {
    if (!Number.isInteger(o.passes) || o.passes < 1 || o.passes > 20)
      throw new Error(`lineScene: passes must be an integer in [1, 20], got ${o.passes}`);
    // from under the first camera's far side to the last camera's and back, each pass on its own line across the row
    const x0 = -fw * 0.3,
      x1 = (K - 1) * sx + fw * 0.3,
      w = fh * 0.18;
    const lineY = (p: number) => (Math.floor(p / 2) % 2 ? -w : w) * (p % 2 ? -1 : 1);
    const legsOf = (from: number, n: number): Leg[] => {
      const legs: Leg[] = [];
      for (let p = from; p < from + n; p++) {
        const y = lineY(p),
          prevY = p ? lineY(p - 1) : w;
        if (y !== prevY) legs.push({ to: [p % 2 ? x1 : x0, y] });
        legs.push({ to: [p % 2 ? x0 : x1, y], holdS: 0.5 });
      }
      return legs;
    };
    const passes = new Trajectory({ start: [x0, w], startHoldS: 2, legs: legsOf(0, o.passes), speedMps: v, accelMps2: 1 });
    const last = passes.at(passes.durationS);
    const next = new Trajectory({
      start: [last.x, last.y],
      headingRad: last.headingRad,
      legs: legsOf(o.passes, 1),
      speedMps: v,
      accelMps2: 1,
    });
    const tp = passes.durationS,
      tc = tp + next.durationS;
    return baseScene(
      `line${K}p${o.passes}`,
      rig,
      o,
      [{ trajectory: chain(passes, next) }],
      [
        { name: 'preroll', fromS: 0, toS: 2 },
        { name: 'wand', fromS: 0, toS: tp },
        { name: 'crossing', fromS: tp, toS: tc },
        { name: 'tail', fromS: tc, toS: tc + TAIL_S },
      ],
    );
  }
  const wand = lineWand(rig);
  const endX = (K - 1) * sx + fw * 0.22,
    weave = fh * 0.18;
  // out weaving through every overlap at cruise speed (stopping under camera centres), back on the other side
  // from the last overlap to the far end, back to the first camera's far side, and forward again to the second camera:
  // every overlap is crossed in both directions
  const crossLegs: Leg[] = [{ to: [(K - 1) * sx, -weave] }, { to: [endX, 0], holdS: 1 }];
  for (let c = K - 2; c >= 0; c--) crossLegs.push({ to: [c * sx, c % 2 ? -weave : weave] });
  crossLegs.push({ to: [-fw * 0.2, 0], holdS: 0.5 }, { to: [sx, 0], holdS: 1 });
  const last = wand.at(wand.durationS);
  const cross = new Trajectory({ start: [last.x, last.y], headingRad: last.headingRad, legs: crossLegs, speedMps: v });
  const tw = wand.durationS,
    tc = tw + cross.durationS;
  return baseScene(
    `line${K}`,
    rig,
    o,
    [{ trajectory: chain(wand, cross) }],
    [
      { name: 'preroll', fromS: 0, toS: 2 },
      { name: 'wand', fromS: 0, toS: tw },
      { name: 'crossing', fromS: tw, toS: tc },
      { name: 'tail', fromS: tc, toS: tc + TAIL_S },
    ],
  );
}

/**
 * A 2 × 2 grid: a stop-and-go wand with one marker along both overlap strips and at the four-camera centre, then two
 * robots that drive round the square of camera centres on opposite sides (never meeting), once each way.
 */
export function gridScene(o: SceneOptions = {}): MultiCamScene {
  const rig = makeRig({ rows: 2, cols: 2, ...o.rig, placementErrors: o.rig?.placementErrors ?? { seed: o.seed ?? 1 } });
  const [sx, sy] = rig.spacingM,
    [fw, fh] = rig.footprintM;
  const ovx = fw - sx,
    ovy = fh - sy;
  // a "+" through the vertical strip every column pair shares and the horizontal strip every row pair shares; the
  // centre spot is seen by all four cameras
  const ax = ovx * 0.22,
    ay = ovy * 0.22,
    ly = fh * 0.3,
    lx = fw * 0.3;
  const hold = WAND_HOLD_S,
    v0 = WAND_SPEED_MPS;
  const spots: Vec2[] = [
    [sx / 2 - ax, ly],
    [sx / 2 + ax, 0],
    [sx / 2 - ax, -sy / 2 + ay], // down the vertical strip…
    [sx / 2 + ax, -sy],
    [sx / 2 - ax, -sy - ly],
    [sx + lx, -sy / 2 - ay],
    [sx, -sy / 2 + ay],
    [sx / 2 + ax, -sy / 2 - ay], // …then along the horizontal one
    [0, -sy / 2 + ay],
    [-lx, -sy / 2 - ay],
    [sx / 2, -sy / 2], // and the four-camera centre
  ];
  const v = o.speedMps ?? 0.35;
  if (o.passes !== undefined) {
    if (!Number.isInteger(o.passes) || o.passes < 1 || o.passes > 20)
      throw new Error(`gridScene: passes must be an integer in [1, 20], got ${o.passes}`);
    // two robots lap the square through the camera centres on opposite sides (every side crosses one overlap), a lap
    // each pass: alternately the other way round, and every second lap a little inside / outside the square
    const w = Math.min(ovx, ovy, fh * 0.15);
    const lapLegs = (startAt: number, from: number, n: number): Leg[] => {
      const legs: Leg[] = [];
      for (let p = from; p < from + n; p++) {
        const d = Math.floor(p / 2) % 2 ? w : -w;
        const sq: Vec2[] = [
          [-d, d],
          [sx + d, d],
          [sx + d, -sy - d],
          [-d, -sy - d],
        ];
        const order = p % 2 ? [3, 2, 1, 0] : [1, 2, 3, 0];
        for (const k of order) legs.push({ to: sq[(startAt + k) % 4] });
        legs[legs.length - 1].holdS = 0.5;
      }
      return legs;
    };
    const mk = (startAt: number, from: number, n: number, start: Vec2, hold = 0) =>
      new Trajectory({ start, startHoldS: hold, legs: lapLegs(startAt, from, n), speedMps: v, accelMps2: 1 });
    const corner = (k: number): Vec2 =>
      [
        [w, -w],
        [sx - w, -w],
        [sx - w, -sy + w],
        [w, -sy + w],
      ][k] as Vec2;
    const a1 = mk(0, 0, o.passes, corner(0), 2),
      b1 = mk(2, 0, o.passes, corner(2), 2);
    const ea = a1.at(a1.durationS),
      eb = b1.at(b1.durationS);
    const a2 = mk(0, o.passes, 1, [ea.x, ea.y]),
      b2 = mk(2, o.passes, 1, [eb.x, eb.y]);
    const tp = Math.max(a1.durationS, b1.durationS),
      tc = tp + Math.max(a2.durationS, b2.durationS);
    return baseScene(
      `grid2x2p${o.passes}`,
      rig,
      o,
      [{ trajectory: chain(a1, a2) }, { trajectory: chain(b1, b2) }],
      [
        { name: 'preroll', fromS: 0, toS: 2 },
        { name: 'wand', fromS: 0, toS: tp },
        { name: 'crossing', fromS: tp, toS: tc },
        { name: 'tail', fromS: tc, toS: tc + TAIL_S },
      ],
    );
  }
  const wand = new Trajectory({
    start: [0, 0],
    startHoldS: 2,
    legs: spots.map((to) => ({ to, speedMps: v0, holdS: hold })),
    speedMps: v0,
    accelMps2: WAND_ACCEL_MPS2,
    turnInPlace: false,
  });
  const tw = wand.durationS;
  // the square through the four camera centres: every side crosses one overlap
  const corners: Vec2[] = [
    [0, 0],
    [sx, 0],
    [sx, -sy],
    [0, -sy],
  ];
  const loop = (startAt: number): { start: Vec2; legs: Leg[] } => {
    const seq = [1, 2, 3, 4].map((k) => corners[(startAt + k) % 4]);
    const back = [3, 2, 1, 0].map((k) => corners[(startAt + k) % 4]);
    return {
      start: corners[startAt],
      legs: [
        ...seq.slice(0, 3).map((to) => ({ to })),
        { to: seq[3], holdS: 1 },
        ...back.slice(0, 3).map((to) => ({ to })),
        { to: back[3], holdS: 1 },
      ],
    };
  };
  // robot A drives from where the wand ended to its start corner; B stands on the opposite corner until A sets off,
  // then both go round the square (always on opposite sides, so they never meet) and back
  const la = loop(0),
    lb = loop(2);
  const end = wand.at(tw);
  const crossA = new Trajectory({ start: [end.x, end.y], legs: [{ to: la.start, holdS: 1 }, ...la.legs], speedMps: v });
  const crossB = new Trajectory({ start: lb.start, startHoldS: crossA.durationS - lbDuration(lb, v), legs: lb.legs, speedMps: v });
  const T = tw + crossA.durationS;
  return baseScene(
    'grid2x2',
    rig,
    o,
    [{ trajectory: chain(wand, crossA) }, { trajectory: shifted(crossB, tw), visibleS: [tw, T + TAIL_S] }],
    [
      { name: 'preroll', fromS: 0, toS: 2 },
      { name: 'wand', fromS: 0, toS: tw },
      { name: 'crossing', fromS: tw, toS: T },
      { name: 'tail', fromS: T, toS: T + TAIL_S },
    ],
  );
}

function lbDuration(l: { start: Vec2; legs: Leg[] }, v: number): number {
  return new Trajectory({ start: l.start, legs: l.legs, speedMps: v }).durationS;
}

/** `a` then `b` (b should start where a ends). */
export function chain(a: Motion, b: Motion): Motion {
  return { durationS: a.durationS + b.durationS, at: (s) => (s < a.durationS ? a.at(s) : b.at(s - a.durationS)) };
}

/** `b` delayed by `offsetS` (standing at its start before). */
export function shifted(b: Motion, offsetS: number): Motion {
  return { durationS: b.durationS + offsetS, at: (s) => b.at(s - offsetS) };
}

/** Scene seconds of a video frame. */
export const frameTimeS = (scene: Pick<MultiCamScene, 'fps'>, frame: number) => frame / scene.fps;

/** The phase's frame range [from, to). */
export function phaseFrames(scene: MultiCamScene, name: string): [number, number] {
  const p = scene.phases.find((x) => x.name === name);
  if (!p) throw new Error(`scene ${scene.name}: no phase ${name} (has ${scene.phases.map((x) => x.name).join(', ')})`);
  return [Math.round(p.fromS * scene.fps), Math.min(scene.frames, Math.round(p.toS * scene.fps))];
}

// ---------------------------------------------------------------- truth

export interface MarkerTruth {
  target: number;
  /** World floor position of the marker centre, m, and the same in the hub's frame (origin camera's floor frame). */
  world: Vec2;
  hub: Vec2;
  headingRad: number;
  speedMps: number;
}

export interface CameraMarkerTruth {
  target: number;
  /** Distorted pixel of the true centre, and distance of the marker's outer circle to each frame edge, px (negative = cut). */
  centrePx: Vec2;
  edgePx: { left: number; right: number; top: number; bottom: number };
  /** The whole outer circle is inside the frame. */
  inFrame: boolean;
  /** Some of the marker is inside the frame. */
  partly: boolean;
}

/** Markers on the floor at a frame, world truth. */
export function sceneTruth(scene: MultiCamScene, frame: number): MarkerTruth[] {
  return sceneTruthAtS(scene, frameTimeS(scene, frame));
}

/** World truth of the markers at scene time t, s. */
export function sceneTruthAtS(scene: MultiCamScene, t: number): MarkerTruth[] {
  const out: MarkerTruth[] = [];
  scene.targets.forEach((tg, i) => {
    if (tg.visibleS && !(t >= tg.visibleS[0] && t < tg.visibleS[1])) return;
    const s = tg.trajectory.at(t);
    out.push({ target: i, world: [s.x, s.y], hub: toOriginFrame(scene.rig, [s.x, s.y]), headingRad: s.headingRad, speedMps: s.speedMps });
  });
  return out;
}

/** What one camera sees of the markers at a frame. */
export function cameraTruth(scene: MultiCamScene, cam: RigCamera, markers: MarkerTruth[]): CameraMarkerTruth[] {
  const m = cam.model,
    r = scene.outerDiameterM / 2;
  const out: CameraMarkerTruth[] = [];
  for (const mk of markers) {
    const c = worldToCamera(cam, [mk.world[0], mk.world[1], scene.markerHeightM]);
    if (!(c[2] > 0)) continue;
    const centrePx = projectPoint(m, c);
    let minU = Infinity,
      maxU = -Infinity,
      minV = Infinity,
      maxV = -Infinity;
    for (let k = 0; k < 32; k++) {
      const a = (k / 32) * 2 * Math.PI;
      const q = projectPoint(m, worldToCamera(cam, [mk.world[0] + r * Math.cos(a), mk.world[1] + r * Math.sin(a), scene.markerHeightM]));
      minU = Math.min(minU, q[0]);
      maxU = Math.max(maxU, q[0]);
      minV = Math.min(minV, q[1]);
      maxV = Math.max(maxV, q[1]);
    }
    const edgePx = { left: minU, right: m.width - 1 - maxU, top: minV, bottom: m.height - 1 - maxV };
    const inFrame = Math.min(edgePx.left, edgePx.right, edgePx.top, edgePx.bottom) >= 0;
    const partly = maxU >= -0.5 && minU <= m.width - 0.5 && maxV >= -0.5 && minV <= m.height - 0.5;
    if (partly) out.push({ target: mk.target, centrePx, edgePx, inFrame, partly });
  }
  return out;
}

// ---------------------------------------------------------------- frame stamp (chroma)

/**
 * Each frame's index is written into the U (Cb) plane: the detector reads only luma, so the stamp is invisible to it,
 * while a page can read it from the VideoFrame's plane 1. 24 cells across the top 4 chroma rows: bits 0..15 the
 * frame index, 16..23 a check byte; a cell is 40 for 0 and 216 for 1.
 */
export const FRAME_STAMP = { bits: 24, rows: 4, zero: 40, one: 216, sampleRow: 1 } as const;

export function stampCheck(index: number): number {
  return ((index & 0xff) ^ ((index >> 8) & 0xff) ^ 0xa5) & 0xff;
}

export function stampCellWidth(chromaWidth: number): number {
  const w = Math.floor(chromaWidth / FRAME_STAMP.bits);
  if (w < 2) throw new Error(`frame stamp: the chroma plane must be at least ${2 * FRAME_STAMP.bits} px wide, got ${chromaWidth}`);
  return w;
}

/** Writes the stamp of `index` (0..65535) into a chroma plane (`chromaWidth` wide, at least 4 rows). */
export function writeFrameStamp(u: Uint8Array, chromaWidth: number, index: number): void {
  if (!Number.isInteger(index) || index < 0 || index > 0xffff)
    throw new Error(`frame stamp: index must be an integer in [0, 65535], got ${index}`);
  const cw = stampCellWidth(chromaWidth);
  const bits = index | (stampCheck(index) << 16);
  for (let row = 0; row < FRAME_STAMP.rows; row++)
    for (let b = 0; b < FRAME_STAMP.bits; b++)
      u.fill((bits >> b) & 1 ? FRAME_STAMP.one : FRAME_STAMP.zero, row * chromaWidth + b * cw, row * chromaWidth + (b + 1) * cw);
}

/** Reads a stamp from a chroma plane with `stride` bytes per row; -1 when there is none (check byte wrong). */
export function readFrameStamp(u: Uint8Array, chromaWidth: number, stride = chromaWidth, offset = 0): number {
  const cw = stampCellWidth(chromaWidth);
  let bits = 0;
  for (let b = 0; b < FRAME_STAMP.bits; b++) if (u[offset + FRAME_STAMP.sampleRow * stride + b * cw + (cw >> 1)] > 128) bits |= 1 << b;
  const index = bits & 0xffff;
  return bits >>> 16 === stampCheck(index) ? index : -1;
}

// ---------------------------------------------------------------- rendering

export interface RenderedScene {
  scene: MultiCamScene;
  dir: string;
  /** Per slot: the .y4m path and the truth JSON path. */
  videos: Record<string, { y4m: string; truth: string }>;
  /** World truth of every frame (also written to dir/truth.json). */
  truth: MarkerTruth[][];
  /** Whether the videos came from the cache. */
  cached: boolean;
  /** Render wall time, ms, and frames actually ray-cast (the rest reuse empty floor frames). */
  renderMs: number;
  framesRendered: number;
}

/** Everything the pixels depend on, for the cache key. */
function sceneKey(scene: MultiCamScene): string {
  const samples: number[] = [];
  for (let f = 0; f < scene.frames; f += 7) for (const m of sceneTruth(scene, f)) samples.push(m.world[0], m.world[1], m.headingRad);
  const h = createHash('sha256')
    .update(JSON.stringify({ ...scene, targets: scene.targets.length, samples, v: 2 }))
    .digest('hex');
  return h.slice(0, 16);
}

/** Scene objects (camera frame) of the markers a camera sees partly or whole. */
function objectsFor(scene: MultiCamScene, cam: RigCamera, markers: MarkerTruth[], seen: CameraMarkerTruth[]): ScenePlanar[] {
  const objects: ScenePlanar[] = [];
  const Rwc = worldFromCameraR(cam.yawRad);
  for (const s of seen) {
    const mk = markers.find((m) => m.target === s.target)!;
    const c = Math.cos(mk.headingRad),
      si = Math.sin(mk.headingRad);
    // plane axes in the world: x = heading, y = z × x with z pointing down (away from the camera), normal down
    const axes: Vec3[] = [
      [c, si, 0],
      [si, -c, 0],
      [0, 0, -1],
    ];
    // columns in the camera frame: Rwcᵀ · axis
    const colsCam = axes.map((a) => [0, 1, 2].map((k) => Rwc[k] * a[0] + Rwc[3 + k] * a[1] + Rwc[6 + k] * a[2]));
    const R = [
      colsCam[0][0],
      colsCam[1][0],
      colsCam[2][0],
      colsCam[0][1],
      colsCam[1][1],
      colsCam[2][1],
      colsCam[0][2],
      colsCam[1][2],
      colsCam[2][2],
    ];
    objects.push({
      kind: 'roundel',
      position: worldToCamera(cam, [mk.world[0], mk.world[1], scene.markerHeightM]),
      R,
      outerDiameterM: scene.outerDiameterM,
      innerDiameterM: scene.innerDiameterM,
    });
  }
  return objects;
}

/** Pixel boxes [x0, x1) × [y0, y1) around each marker's paper square (merged where they overlap), clipped to the frame. */
function patchBoxes(
  scene: MultiCamScene,
  cam: RigCamera,
  markers: MarkerTruth[],
  seen: CameraMarkerTruth[],
): { x0: number; y0: number; x1: number; y1: number }[] {
  const m = cam.model,
    half = (scene.outerDiameterM * 1.3 * Math.SQRT2) / 2;
  let boxes: { x0: number; y0: number; x1: number; y1: number }[] = [];
  for (const s of seen) {
    const mk = markers.find((x) => x.target === s.target)!;
    let x0 = Infinity,
      y0 = Infinity,
      x1 = -Infinity,
      y1 = -Infinity;
    for (let k = 0; k < 32; k++) {
      const a = (k / 32) * 2 * Math.PI;
      const q = projectPoint(
        m,
        worldToCamera(cam, [mk.world[0] + half * 1.08 * Math.cos(a), mk.world[1] + half * 1.08 * Math.sin(a), scene.markerHeightM]),
      );
      x0 = Math.min(x0, q[0]);
      x1 = Math.max(x1, q[0]);
      y0 = Math.min(y0, q[1]);
      y1 = Math.max(y1, q[1]);
    }
    boxes.push({
      x0: Math.max(0, Math.floor(x0) - 3),
      y0: Math.max(0, Math.floor(y0) - 3),
      x1: Math.min(m.width, Math.ceil(x1) + 4),
      y1: Math.min(m.height, Math.ceil(y1) + 4),
    });
  }
  boxes = boxes.filter((b) => b.x1 > b.x0 && b.y1 > b.y0);
  for (let merged = true; merged;) {
    merged = false;
    for (let i = 0; i < boxes.length && !merged; i++)
      for (let j = i + 1; j < boxes.length && !merged; j++) {
        const a = boxes[i],
          b = boxes[j];
        if (a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1) {
          boxes[i] = { x0: Math.min(a.x0, b.x0), y0: Math.min(a.y0, b.y0), x1: Math.max(a.x1, b.x1), y1: Math.max(a.y1, b.y1) };
          boxes.splice(j, 1);
          merged = true;
        }
      }
  }
  return boxes;
}

/** Paper around the marker is 1.3 × its outer diameter: a camera needs a frame rendered when that square touches it. */
function touches(scene: MultiCamScene, cam: RigCamera, markers: MarkerTruth[]): CameraMarkerTruth[] {
  const big = { ...scene, outerDiameterM: scene.outerDiameterM * 1.3 * Math.SQRT2 };
  const near = new Set(cameraTruth(big, cam, markers).map((t) => t.target));
  const exact = cameraTruth(scene, cam, markers);
  // markers whose paper is in view but whose ring is not still need rendering
  for (const t of near)
    if (!exact.some((e) => e.target === t))
      exact.push({ ...cameraTruth(big, cam, markers).find((x) => x.target === t)!, inFrame: false, partly: false });
  return exact;
}

/**
 * Renders every camera's video of `scene` into `cacheDir/<scene>-<hash>/` (skipped when a complete render with the same
 * key is there): `<slot>.y4m` (C420jpeg, luma = the rendered grey, frame index stamped in the U plane) and `<slot>.json`
 * (camera, true and nominal pose, and per frame what it sees), plus `truth.json` (world truth per frame).
 */
export function renderMultiCamScene(scene: MultiCamScene, cacheDir: string, log?: (line: string) => void): RenderedScene {
  const dir = join(cacheDir, `${scene.name}-${sceneKey(scene)}`);
  mkdirSync(dir, { recursive: true });
  const videos: RenderedScene['videos'] = {};
  for (const cam of scene.rig.cameras) videos[cam.slot] = { y4m: join(dir, `${cam.slot}.y4m`), truth: join(dir, `${cam.slot}.json`) };
  const truth: MarkerTruth[][] = [];
  for (let f = 0; f < scene.frames; f++) truth.push(sceneTruth(scene, f));
  const done = join(dir, 'complete');
  if (existsSync(done)) return { scene, dir, videos, truth, cached: true, renderMs: 0, framesRendered: 0 };
  const t0 = Date.now();
  let rendered = 0;
  for (const cam of scene.rig.cameras) {
    const m = cam.model;
    if (m.width % 2 || m.height % 2)
      throw new Error(`renderMultiCamScene: width and height must be even for 4:2:0 video, got ${m.width}×${m.height}`);
    const tmp = `${videos[cam.slot].y4m}.part`;
    const fd = openSync(tmp, 'w');
    writeSync(fd, y4mHeader(m.width, m.height, scene.fps));
    const chroma = new Uint8Array((m.width * m.height) / 2).fill(128);
    const cw = m.width / 2;
    const u = chroma.subarray(0, (m.width * m.height) / 4);
    const empty: Uint8Array[] = [];
    const frameBuf = new Uint8Array(m.width * m.height);
    const perFrame: { frame: number; markers: CameraMarkerTruth[] }[] = [];
    const lagS = scene.videoLagS?.[cam.slot] ?? 0;
    for (let f = 0; f < scene.frames; f++) {
      // what this camera shows at frame f: the world lagS earlier when its video runs late
      const shown = lagS ? sceneTruthAtS(scene, Math.max(0, frameTimeS(scene, f) - lagS)) : truth[f];
      const seen = touches(scene, cam, shown);
      // the empty floor: a few noise realisations, reused; markers are ray-cast only in patches around them
      const k = f % 6;
      if (!empty[k])
        empty[k] = renderScene({
          camera: m,
          objects: [],
          background: scene.background,
          noiseSigma: scene.noiseSigma,
          seed: scene.seed * 977 + k * 13 + cam.row * 5 + cam.col + 1,
        }).luma;
      let luma = empty[k];
      if (seen.length) {
        luma = frameBuf;
        luma.set(empty[k]);
        const objects = objectsFor(scene, cam, shown, seen);
        for (const box of patchBoxes(scene, cam, shown, seen)) {
          // a crop of the camera: same model with the principal point shifted, so patch pixel (i, j) is image pixel (x0 + i, y0 + j)
          const crop: CameraModel = { ...m, width: box.x1 - box.x0, height: box.y1 - box.y0, cx: m.cx - box.x0, cy: m.cy - box.y0 };
          const patch = renderScene({
            camera: crop,
            objects,
            background: scene.background,
            supersample: scene.supersample,
            noiseSigma: scene.noiseSigma,
            seed: scene.seed * 100003 + f * 31 + cam.row * 7 + cam.col + 1,
          }).luma;
          for (let j = 0; j < crop.height; j++)
            luma.set(patch.subarray(j * crop.width, (j + 1) * crop.width), (box.y0 + j) * m.width + box.x0);
        }
        rendered++;
      }
      writeFrameStamp(u, cw, f);
      writeSync(fd, 'FRAME\n');
      writeSync(fd, luma);
      writeSync(fd, chroma);
      perFrame.push({ frame: f, markers: seen.filter((s) => s.partly) });
    }
    closeSync(fd);
    renameSync(tmp, videos[cam.slot].y4m);
    writeFileSync(
      videos[cam.slot].truth,
      JSON.stringify({
        slot: cam.slot,
        camera: m,
        fps: scene.fps,
        frames: scene.frames,
        nominalM: cam.nominalM,
        positionM: cam.positionM,
        yawRad: cam.yawRad,
        error: cam.error,
        truthInHubFrame: trueFloorPoseInOriginFrame(scene.rig, cam.slot),
        perFrame,
      }),
    );
    log?.(`rendered ${scene.name} ${cam.slot}: ${scene.frames} frames`);
  }
  writeFileSync(
    join(dir, 'truth.json'),
    JSON.stringify({
      name: scene.name,
      fps: scene.fps,
      frames: scene.frames,
      phases: scene.phases,
      heightM: scene.rig.heightM,
      spacingM: scene.rig.spacingM,
      outerDiameterM: scene.outerDiameterM,
      innerDiameterM: scene.innerDiameterM,
      worldFrame: 'world: the rendered floor; hub: the origin camera r0c0 floor frame (x = image u, y = −image v) at its nominal position',
      cameras: scene.rig.cameras.map((c) => ({
        slot: c.slot,
        nominalM: c.nominalM,
        positionM: c.positionM,
        yawRad: c.yawRad,
        error: c.error,
        truthInHubFrame: trueFloorPoseInOriginFrame(scene.rig, c.slot),
      })),
      truth,
    }),
  );
  writeFileSync(done, String(Date.now()));
  return { scene, dir, videos, truth, cached: false, renderMs: Date.now() - t0, framesRendered: rendered };
}
