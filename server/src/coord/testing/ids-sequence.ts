// The ID-stability run of issue 8: four coded robots turning and crossing under one downward camera, rendered with
// motion blur (@roundel/scene robotsSequence) → the real wasm detector with ID decoding → camera-side pose (conic
// pose, the code picks the solution, yaw) → the hub's Coordinator. Counts ID flips in the tracks the hub publishes.
//   npx tsx server/src/coord/testing/ids-sequence.ts [--frames 3000] [--start 0] [--exposure 16] [--blur 0.7] [--noise 2]
// (build the wasm first).
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { createDetector, detectorWasmUrl, makeIdSet, resolvePoseByCode, type Target } from '@roundel/detector';
import { ellipseToPose, projectPoint, undistortPixel, type CameraModel } from '@roundel/geometry';
import { computeEdgeDistances, type DetectedTarget, type Pose } from '@roundel/protocol';
import { robotsSequence } from '@roundel/scene';
import { Coordinator } from '../coordinator.ts';

export interface IdsSequenceOptions {
  /** Frames to run, from `startFrame` (default 0) of the 3000-frame sequence. */
  frames: number;
  startFrame?: number;
  /** Marker IDs of the four robots (default 1, 7, 12, 23 of the 8-bit, Hamming-1 set). */
  ids?: number[];
  seed?: number;
  /** Rendering conditions (robotsSequence defaults: exposure 16 ms, optical blur σ 0.7 px, noise σ 2). */
  exposureMs?: number;
  blurSigmaPx?: number;
  noiseSigma?: number;
  /** Called every 100 frames with the frame index (progress). */
  progress?: (frame: number) => void;
}

export interface IdsSequenceResult {
  frames: number;
  /** Detector: targets found / robot views; decoded right, unknown, wrong. */
  robotViews: number;
  detected: number;
  decodedRight: number;
  decodedUnknown: number;
  decodedWrong: number;
  /** Published poses, and how many carried the marker ID of the robot they are on (nearest truth within 0.1 m). */
  poses: number;
  posesWithRightId: number;
  /** A track whose published markerId changed, a published ID on the wrong robot, or a targetId that moved to another robot. */
  idFlips: number;
  wrongIdPoses: number;
  trackSwaps: number;
  /** Poses published without a marker ID (t<n> names). */
  posesWithoutId: number;
  /** Per robot: fraction of frames with a published pose under its own m<id>. */
  coverage: Record<string, number>;
  /** Published heading vs truth heading, degrees. */
  yawErrMedianDeg: number;
  yawErrP95Deg: number;
  /** World position error of published poses, mm (median). */
  positionErrMedianMm: number;
  /** Distinct target names published. */
  targetIds: string[];
  /** Closest approach of two robots in the frames run, m. */
  minSeparationM: number;
  /** Wall time: render, detect (incl. ID decoding), decode only (inside detect), ms per frame (medians). */
  renderMsPerFrame: number;
  detectMsPerFrame: number;
  idsMsPerFrame: number;
}

const OUTER = 0.122,
  INNER = 0.05;

const clampAngle = (a: number) => {
  let x = a;
  while (x <= -Math.PI / 2) x += Math.PI;
  while (x > Math.PI / 2) x -= Math.PI;
  return x;
};

/** What the camera worker sends per target (apps/camera/src/worker/locate.ts does the same). */
export function locate(targets: Target[], cam: CameraModel, width: number, height: number): DetectedTarget[] {
  const codeCamera = {
    project: (p: [number, number, number]) => projectPoint(cam, p),
    unproject: (u: number, v: number) => undistortPixel(cam, u, v),
  };
  return targets.map((t) => {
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
      edgeDistances: computeEdgeDistances(ellipse, width, height),
      score: Math.min(1, Math.max(0, t.score)),
    };
    if (typeof t.id === 'number') {
      d.id = t.id;
      d.idConfidence = t.idConfidence ?? 0;
      if (t.yaw !== undefined) d.yaw = t.yaw;
    }
    const p = ellipseToPose(cam, ellipse, OUTER, { inner: t.inner, innerDiameterM: INNER, pixelNoisePx: 0.1 });
    const r = resolvePoseByCode(t, p, p.alternative, codeCamera, { discriminationPx: p.discriminationPx });
    d.u = r.weight * p.centrePx[0] + (1 - r.weight) * p.alternative.centrePx[0];
    d.v = r.weight * p.centrePx[1] + (1 - r.weight) * p.alternative.centrePx[1];
    d.positionCam = r.position;
    d.normalCam = r.normal;
    d.stdM = p.stdM;
    if (d.id !== undefined && r.yawRad !== null) d.yaw = r.yawRad;
    return d;
  });
}

const median = (xs: number[]) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[s.length >> 1] : NaN;
};
const quantile = (xs: number[], q: number) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : NaN;
};
const angleDiff = (a: number, b: number) => Math.abs(((a - b + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);

export async function runIdsSequence(o: IdsSequenceOptions): Promise<IdsSequenceResult> {
  const set = makeIdSet(8, 1);
  const ids = o.ids ?? [1, 7, 12, 23];
  const start = o.startFrame ?? 0;
  if (!Number.isInteger(start) || start < 0 || !Number.isInteger(o.frames) || o.frames < 1 || start + o.frames > 3000) {
    throw new Error(
      `runIdsSequence: need integers startFrame >= 0 and frames >= 1 with startFrame + frames <= 3000, got ${start} + ${o.frames}`,
    );
  }
  const seq = robotsSequence({
    robots: ids.map((id) => ({ id, code: set.codes[id] })),
    frames: 3000,
    seed: o.seed ?? 1,
    exposureMs: o.exposureMs,
    blurSigmaPx: o.blurSigmaPx,
    noiseSigma: o.noiseSigma,
  });
  const det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER });
  const camH = seq.worldFromCamera.t[2];
  const coord = new Coordinator({ grid: { rows: 1, cols: 1, spacingM: [2, 2], cameraHeightM: camH }, now: () => 0 });
  coord.addCamera('r0c0', seq.camera);
  const r: IdsSequenceResult = {
    frames: o.frames,
    robotViews: 0,
    detected: 0,
    decodedRight: 0,
    decodedUnknown: 0,
    decodedWrong: 0,
    poses: 0,
    posesWithRightId: 0,
    idFlips: 0,
    wrongIdPoses: 0,
    trackSwaps: 0,
    posesWithoutId: 0,
    coverage: {},
    yawErrMedianDeg: NaN,
    yawErrP95Deg: NaN,
    positionErrMedianMm: NaN,
    targetIds: [],
    minSeparationM: seq.minSeparationM,
    renderMsPerFrame: NaN,
    detectMsPerFrame: NaN,
    idsMsPerFrame: NaN,
  };
  const lastMarker = new Map<string, number | undefined>(),
    lastRobot = new Map<string, number>();
  const covered = new Map<number, number>(ids.map((id) => [id, 0]));
  const yawErr: number[] = [],
    posErr: number[] = [],
    renderMs: number[] = [],
    detectMs: number[] = [],
    idsMs: number[] = [];
  const names = new Set<string>();
  const t0Ms = 1_000_000;
  let minSep = Infinity;
  for (let f = start; f < start + o.frames; f++) {
    if (o.progress && f % 100 === 0) o.progress(f);
    const a = performance.now();
    const frame = seq.render(f);
    for (let i = 0; i < frame.robots.length; i++)
      for (let j = i + 1; j < frame.robots.length; j++) {
        minSep = Math.min(
          minSep,
          Math.hypot(frame.robots[i].position[0] - frame.robots[j].position[0], frame.robots[i].position[1] - frame.robots[j].position[1]),
        );
      }
    const b = performance.now();
    const res = det.detect(frame.luma, frame.width, frame.height);
    detectMs.push(performance.now() - b);
    idsMs.push(res.stats.timingsMs.ids);
    renderMs.push(b - a);
    for (const rb of frame.robots) {
      r.robotViews++;
      const g = res.targets.find((t) => Math.hypot(t.outer.cx - rb.centrePx[0], t.outer.cy - rb.centrePx[1]) < 4);
      if (!g) continue;
      r.detected++;
      if (g.id === null || g.id === undefined) r.decodedUnknown++;
      else if (g.id === rb.id) r.decodedRight++;
      else r.decodedWrong++;
    }
    const captureMs = t0Ms + frame.timeMs;
    const targets = locate(res.targets, seq.camera, frame.width, frame.height);
    const out = coord.onDetections(
      'r0c0',
      {
        type: 'detections',
        frameId: f,
        captureTimeMs: captureMs,
        frameWidth: frame.width,
        frameHeight: frame.height,
        processingMs: 5,
        targets,
      },
      captureMs + 8,
    );
    coord.tick(captureMs + 9);
    const seenThisFrame = new Set<number>();
    for (const p of out.poses as Pose[]) {
      r.poses++;
      names.add(p.targetId);
      // the robot this pose is on
      let best = -1,
        bestD = Infinity;
      frame.robots.forEach((rb, k) => {
        const d = Math.hypot(rb.position[0] - p.position[0], rb.position[1] - p.position[1]);
        if (d < bestD) {
          bestD = d;
          best = k;
        }
      });
      const rb = frame.robots[best];
      posErr.push(bestD * 1000);
      if (p.markerId === undefined) r.posesWithoutId++;
      else if (bestD < 0.1 && p.markerId === rb.id) {
        r.posesWithRightId++;
        seenThisFrame.add(rb.id);
      } else r.wrongIdPoses++;
      if (lastMarker.has(p.targetId) && lastMarker.get(p.targetId) !== undefined && lastMarker.get(p.targetId) !== p.markerId) r.idFlips++;
      lastMarker.set(p.targetId, p.markerId);
      if (bestD < 0.1) {
        if (lastRobot.has(p.targetId) && lastRobot.get(p.targetId) !== rb.id) r.trackSwaps++;
        lastRobot.set(p.targetId, rb.id);
      }
      if (p.yaw !== undefined && p.markerId === rb.id) yawErr.push((angleDiff(p.yaw, rb.headingRad) * 180) / Math.PI);
    }
    for (const id of seenThisFrame) covered.set(id, (covered.get(id) ?? 0) + 1);
  }
  for (const [id, n] of covered) r.coverage[`m${id}`] = n / o.frames;
  r.yawErrMedianDeg = median(yawErr);
  r.yawErrP95Deg = quantile(yawErr, 0.95);
  r.positionErrMedianMm = median(posErr);
  r.targetIds = [...names].sort();
  r.minSeparationM = minSep;
  r.renderMsPerFrame = median(renderMs);
  r.detectMsPerFrame = median(detectMs);
  r.idsMsPerFrame = median(idsMs);
  return r;
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) {
  const arg = (name: string, dflt: number) => {
    const i = process.argv.indexOf(`--${name}`);
    return i > 0 ? Number(process.argv[i + 1]) : dflt;
  };
  const frames = arg('frames', 3000);
  if (!Number.isInteger(frames) || frames < 1)
    throw new Error(`--frames must be a positive integer, got ${process.argv[process.argv.indexOf('--frames') + 1]}`);
  const t0 = performance.now();
  const opt = (name: string) => (process.argv.includes(`--${name}`) ? arg(name, NaN) : undefined);
  const res = await runIdsSequence({
    frames,
    startFrame: opt('start'),
    exposureMs: opt('exposure'),
    blurSigmaPx: opt('blur'),
    noiseSigma: opt('noise'),
    progress: (f) => process.stderr.write(`frame ${f}/${frames} (${((performance.now() - t0) / 1000).toFixed(0)} s)\n`),
  });
  console.log(JSON.stringify(res, null, 2));
  console.log(
    `${frames} frames in ${((performance.now() - t0) / 1000).toFixed(0)} s: ID flips ${res.idFlips}, wrong-ID poses ${res.wrongIdPoses}, track swaps ${res.trackSwaps}`,
  );
}
