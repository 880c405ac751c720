// A rendered sequence of four coded robots driving on a floor under one downward camera: they turn all the time
// (heading = direction of travel) and their paths cross. Per-robot motion blur (each robot moves and turns at its
// own speed during the exposure). Only the regions around the robots are re-rendered each frame; the static floor
// is rendered once. Ground truth per frame: world position, heading and the marker's zero-phase yaw.
import type { CameraModel, RoundelCode, ScenePlanar, Vec3 } from './types.ts';
import { makeCamera, projectPoint } from './camera.ts';
import { renderScene } from './render.ts';
import { gaussianBlur } from './degrade.ts';
import { createRng } from './random.ts';
import { canonicalRotation } from './objects.ts';

export interface RobotsSequenceOptions {
  /** Marker IDs of the four robots and their canonical code values (from @roundel/detector's makeIdSet: codes[id]). */
  robots: { id: number; code: number }[];
  /** Code bits (default 8). */
  bits?: number;
  /** Frames in the sequence (default 3000) and frame rate (default 30). */
  frames?: number;
  fps?: number;
  /** Image size (default 960 x 540) and horizontal field of view, degrees (default 60). */
  width?: number;
  height?: number;
  hfovDeg?: number;
  /** Camera height above the floor (default 2.0 m) and height of the marker on each robot (default 0.15 m). */
  cameraHeightM?: number;
  markerHeightM?: number;
  /** Exposure time for motion blur, ms (default 16), rendered as this many sub-frames (default 3). */
  exposureMs?: number;
  blurSteps?: number;
  /** Optical blur sigma, px (default 0.7), read noise sigma, grey levels (default 2). */
  blurSigmaPx?: number;
  noiseSigma?: number;
  /** Supersampling per axis (default 2). */
  supersample?: number;
  seed?: number;
}

export interface RobotTruth {
  id: number;
  /** World position of the marker centre (floor z = 0, z up), m. */
  position: Vec3;
  /** Direction of travel = heading about world z, rad; the marker's zero phase points along it. */
  headingRad: number;
  /** World velocity, m/s, and turn rate, rad/s. */
  velocityMps: Vec3;
  turnRateRadPerS: number;
  /** Projected marker centre, px. */
  centrePx: [number, number];
}

export interface RobotsFrame {
  index: number;
  timeMs: number;
  width: number;
  height: number;
  luma: Uint8Array;
  robots: RobotTruth[];
}

/** Camera above the world origin looking straight down: camera x = world x, camera y = −world y, camera z = −world z. */
export const ROBOTS_CAMERA_R: readonly number[] = Object.freeze([1, 0, 0, 0, -1, 0, 0, 0, -1]);

const OUTER_M = 0.122,
  INNER_M = 0.05;
/** Robot body footprint (m), drawn as a dark plate under the marker's paper square. */
const BODY_W = 0.26,
  BODY_L = 0.2;

/** All robots drive on one figure-eight (the crossing is its centre), a fraction of a lap apart, each with its own slow speed changes. */
const LAP_S = 18;
const OFFSETS = [0, 0.3, 0.8, 1.55].map((f) => f * Math.PI);

/** Position (unit figure-eight: x = sin θ, y = sin 2θ) and its time derivative for robot k at time tS (s). */
export function robotPose(k: number, tS: number): { x: number; y: number; dx: number; dy: number } {
  const w = (2 * Math.PI) / LAP_S,
    nu = 0.11 + 0.03 * k,
    eps = 0.15;
  const th = w * tS + OFFSETS[k % OFFSETS.length] + eps * Math.sin(nu * tS + 1.7 * k);
  const dth = w + eps * nu * Math.cos(nu * tS + 1.7 * k);
  return { x: Math.sin(th), y: Math.sin(2 * th), dx: Math.cos(th) * dth, dy: 2 * Math.cos(2 * th) * dth };
}

export interface RobotsSequence {
  camera: CameraModel;
  /** World pose of the camera (world ← camera): R = ROBOTS_CAMERA_R, t = [0, 0, cameraHeightM]. */
  worldFromCamera: { R: number[]; t: Vec3 };
  frames: number;
  fps: number;
  truth(index: number): RobotTruth[];
  render(index: number): RobotsFrame;
  /** Smallest distance between two robots over the sequence, m (they never overlap). */
  minSeparationM: number;
}

function num(name: string, v: number | undefined, dflt: number, lo: number, hi: number, integer = false): number {
  const x = v ?? dflt;
  if (typeof x !== 'number' || !Number.isFinite(x) || x < lo || x > hi || (integer && !Number.isInteger(x))) {
    throw new Error(`robotsSequence: ${name} must be ${integer ? 'an integer' : 'a number'} in ${lo}..${hi}, got ${String(v)}`);
  }
  return x;
}

export function robotsSequence(opts: RobotsSequenceOptions): RobotsSequence {
  if (!opts || !Array.isArray(opts.robots) || opts.robots.length < 1 || opts.robots.length > 4) {
    throw new Error('robotsSequence: robots must be an array of 1..4 { id, code }');
  }
  const bits = num('bits', opts.bits, 8, 3, 16, true);
  for (const r of opts.robots) {
    if (!Number.isInteger(r.id) || r.id < 0) throw new Error(`robotsSequence: robot id must be an integer >= 0, got ${String(r.id)}`);
    if (!Number.isInteger(r.code) || r.code < 0 || r.code >= 1 << bits)
      throw new Error(`robotsSequence: robot code must be an integer in 0..${(1 << bits) - 1}, got ${String(r.code)}`);
  }
  const frames = num('frames', opts.frames, 3000, 1, 1e6, true),
    fps = num('fps', opts.fps, 30, 1, 1000);
  const W = num('width', opts.width, 960, 64, 8192, true),
    H = num('height', opts.height, 540, 64, 8192, true);
  const camH = num('cameraHeightM', opts.cameraHeightM, 2, 0.3, 100),
    mH = num('markerHeightM', opts.markerHeightM, 0.15, 0, camH - 0.2);
  const expMs = num('exposureMs', opts.exposureMs, 16, 0, 1000),
    steps = num('blurSteps', opts.blurSteps, 3, 1, 64, true);
  const blur = num('blurSigmaPx', opts.blurSigmaPx, 0.7, 0, 10),
    noise = num('noiseSigma', opts.noiseSigma, 2, 0, 50);
  const ss = num('supersample', opts.supersample, 2, 1, 8, true),
    seed = num('seed', opts.seed, 1, 0, 2 ** 31, true);
  const camera = makeCamera(W, H, { hfovDeg: opts.hfovDeg ?? 60 });
  const depth = camH - mH;
  const toCam = (x: number, y: number, z: number): Vec3 => [x, -y, camH - z];

  // The figure-eight fills the floor area the camera sees at marker height (keeping a robot-sized margin).
  const sx = (W / 2 / camera.fx) * depth - 0.17,
    sy = (H / 2 / camera.fy) * depth - 0.17;
  const pose = (k: number, tS: number) => {
    const p = robotPose(k, tS);
    return { x: p.x * sx, y: p.y * sy, vx: p.dx * sx, vy: p.dy * sy, heading: Math.atan2(p.dy * sy, p.dx * sx) };
  };

  const truth = (index: number): RobotTruth[] => {
    const tS = index / fps;
    return opts.robots.map((r, k) => {
      const p = pose(k, tS);
      const c = projectPoint(camera, toCam(p.x, p.y, mH));
      // turn rate of the scaled path
      const dt = 1e-3,
        q = pose(k, tS + dt);
      let dh = q.heading - p.heading;
      dh = ((dh + 3 * Math.PI) % (2 * Math.PI)) - Math.PI;
      return {
        id: r.id,
        position: [p.x, p.y, mH],
        headingRad: p.heading,
        velocityMps: [p.vx, p.vy, 0],
        turnRateRadPerS: dh / dt,
        centrePx: [c[0], c[1]],
      };
    });
  };

  // Each robot: a dark body plate and, 5 mm above it, the coded roundel on its white paper square, zero phase along the heading.
  const rotZ = (yawCam: number): number[] => {
    const c = Math.cos(yawCam),
      s = Math.sin(yawCam);
    return [c, -s, 0, s, c, 0, 0, 0, 1];
  };
  const codes: RoundelCode[] = opts.robots.map((r) => ({ bits, value: r.code, id: r.id, phaseRad: 0 }));
  // a code value that is not canonical is printed rotated: its zero phase is then `rotation` bits away from plane x
  const phaseOffsets = opts.robots.map((r) => (canonicalRotation(r.code, bits).rotation * 2 * Math.PI) / bits);
  const objectsAt = (tS: number, which: number[]): ScenePlanar[] => {
    const out: ScenePlanar[] = [];
    which.forEach((k) => {
      const p = pose(k, tS);
      // world heading ψ → camera-frame spin −ψ (camera y = −world y); the zero phase then points along the heading
      const R = rotZ(-p.heading - phaseOffsets[k]);
      out.push({ kind: 'paper', position: toCam(p.x, p.y, mH - 0.005), R: rotZ(-p.heading), widthM: BODY_L, heightM: BODY_W, grey: 55 });
      out.push({ kind: 'roundel', position: toCam(p.x, p.y, mH), R, outerDiameterM: OUTER_M, innerDiameterM: INNER_M, code: codes[k] });
    });
    return out;
  };

  // The static floor, rendered once (and once blurred). Crops are rendered on a flat background BG and pasted
  // where they differ from it (robot pixels), so only the body plate's outermost pixels mix with BG instead of the floor.
  const floor = renderScene({ camera, objects: [], floorTexture: true, floorDistanceM: camH, supersample: 1, seed: seed * 7919 + 1 }).luma;
  const floorF = Float32Array.from(floor);
  const floorBlurred = Float32Array.from(floor);
  if (blur > 0) gaussianBlur(floorBlurred, W, H, blur);
  const BG = 111;
  const blurMargin = Math.ceil(3 * blur) + 1;
  // read noise from a table of normal deviates indexed by a fast hash of (pixel, frame)
  const gauss = new Float32Array(1 << 16);
  const grng = createRng(seed * 31 + 5);
  for (let i = 0; i < gauss.length; i += 2) {
    const r = Math.sqrt(-2 * Math.log(1 - grng())),
      a = 2 * Math.PI * grng();
    gauss[i] = noise * r * Math.cos(a);
    gauss[i + 1] = noise * r * Math.sin(a);
  }

  const render = (index: number): RobotsFrame => {
    if (!Number.isInteger(index) || index < 0 || index >= frames)
      throw new Error(`robotsSequence.render: index must be an integer in 0..${frames - 1}, got ${String(index)}`);
    const tS = index / fps;
    const img = Float32Array.from(floorBlurred);
    // boxes around every robot over the exposure (body corners, plus the blur's reach), merged where they overlap
    const margin = 3 + 2 * blurMargin;
    let boxes: { box: [number, number, number, number]; robots: number[] }[] = opts.robots.map((_, k) => {
      let x0 = Infinity,
        y0 = Infinity,
        x1 = -Infinity,
        y1 = -Infinity;
      for (const dtS of [-expMs / 2000, expMs / 2000]) {
        const p = pose(k, tS + dtS);
        const r = 0.5 * Math.hypot(BODY_W, BODY_L);
        for (const [dx, dy] of [
          [-1, -1],
          [1, -1],
          [1, 1],
          [-1, 1],
        ]) {
          const [u, v] = projectPoint(camera, toCam(p.x + dx * r, p.y + dy * r, mH));
          x0 = Math.min(x0, u);
          y0 = Math.min(y0, v);
          x1 = Math.max(x1, u);
          y1 = Math.max(y1, v);
        }
      }
      const box: [number, number, number, number] = [
        Math.max(0, Math.floor(x0) - margin),
        Math.max(0, Math.floor(y0) - margin),
        Math.min(W - 1, Math.ceil(x1) + margin),
        Math.min(H - 1, Math.ceil(y1) + margin),
      ];
      return { box, robots: [k] };
    });
    for (let merged = true; merged;) {
      merged = false;
      outer: for (let i = 0; i < boxes.length; i++)
        for (let j = i + 1; j < boxes.length; j++) {
          const a = boxes[i].box,
            b = boxes[j].box;
          if (a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]) {
            boxes[i] = {
              box: [Math.min(a[0], b[0]), Math.min(a[1], b[1]), Math.max(a[2], b[2]), Math.max(a[3], b[3])],
              robots: [...boxes[i].robots, ...boxes[j].robots],
            };
            boxes.splice(j, 1);
            merged = true;
            break outer;
          }
        }
    }
    boxes = boxes.filter((b) => b.box[2] > b.box[0] && b.box[3] > b.box[1]);
    for (const {
      box: [x0, y0, x1, y1],
      robots: inBox,
    } of boxes) {
      const cw = x1 - x0 + 1,
        ch = y1 - y0 + 1;
      const crop: CameraModel = { ...camera, width: cw, height: ch, cx: camera.cx - x0, cy: camera.cy - y0 };
      const acc = new Float32Array(cw * ch);
      const cover = new Uint8Array(cw * ch);
      for (let s = 0; s < steps; s++) {
        const dtS = steps === 1 ? 0 : ((s + 0.5) / steps - 0.5) * (expMs / 1000);
        const sub = renderScene({ camera: crop, objects: objectsAt(tS + dtS, inBox), background: BG, supersample: ss, seed }).luma;
        for (let p = 0; p < acc.length; p++) {
          const v = sub[p];
          if (v !== BG) cover[p] = 1;
          // sub-frames see the floor where they see the background
          acc[p] += v === BG ? floorF[(y0 + ((p / cw) | 0)) * W + x0 + (p % cw)] : v;
        }
      }
      // unblurred crop = floor + robots; blur it (its margin holds only floor), keep the inner part
      for (let p = 0; p < acc.length; p++) acc[p] = cover[p] ? acc[p] / steps : floorF[(y0 + ((p / cw) | 0)) * W + x0 + (p % cw)];
      if (blur > 0) gaussianBlur(acc, cw, ch, blur);
      const m = blurMargin;
      for (let y = m; y < ch - m; y++) for (let x = m; x < cw - m; x++) img[(y0 + y) * W + x0 + x] = acc[y * cw + x];
    }
    const luma = new Uint8Array(W * H);
    let h = (Math.imul(index + 1, 0x9e3779b1) ^ seed) >>> 0;
    for (let p = 0; p < img.length; p++) {
      h ^= h << 13;
      h ^= h >>> 17;
      h ^= h << 5;
      const v = img[p] + gauss[(h >>> 0) & 0xffff];
      luma[p] = v < 0 ? 0 : v > 255 ? 255 : Math.round(v);
    }
    return { index, timeMs: (index * 1000) / fps, width: W, height: H, luma, robots: truth(index) };
  };

  let minSep = Infinity;
  for (let i = 0; i < frames; i += 3) {
    const t = truth(i);
    for (let a = 0; a < t.length; a++)
      for (let b = a + 1; b < t.length; b++)
        minSep = Math.min(minSep, Math.hypot(t[a].position[0] - t[b].position[0], t[a].position[1] - t[b].position[1]));
  }
  return { camera, worldFromCamera: { R: [...ROBOTS_CAMERA_R], t: [0, 0, camH] }, frames, fps, truth, render, minSeparationM: minSep };
}
