// Virtual cameras in a grid looking straight down at targets moving on the floor; each produces what a phone would send.
import {
  computeEdgeDistances,
  parseSlotId,
  slotId as slotIdOf,
  type Detections,
  type DetectedTarget,
  type GridConfig,
  type Pause,
  type Resume,
  type Status,
} from '@roundel/protocol';
import { mulberry32 } from '@roundel/geometry';
import { DEFAULT_SIM_CAMERA, type SimCamera, type SimMessage, type SimOptions, type SimTarget } from './sim-types.ts';

export { DEFAULT_SIM_CAMERA, type SimCamera, type SimMessage, type SimOptions, type SimTarget };

export class SimWorld {
  readonly cameras: SimCamera[] = [];
  readonly fps: number;
  readonly frameMs: number;
  readonly startTimeMs: number;
  readonly heightM: number;
  readonly spacingM: [number, number];
  private readonly opts: SimOptions;
  private readonly rand: () => number;
  /** Its own stream for coded markers' heading noise (the plain markers' noise stays as it was without coded ones). */
  private readonly yawRand: () => number;
  private frame = 0;
  private byId = new Map<string, SimCamera>();

  constructor(opts: SimOptions) {
    for (const k of ['rows', 'cols'] as const)
      if (!Number.isInteger(opts[k]) || opts[k] < 1 || opts[k] > 32)
        throw new Error(`sim: ${k} must be an integer in [1, 32], got ${opts[k]}`);
    this.opts = opts;
    this.fps = opts.fps ?? 30;
    if (!(this.fps > 0 && this.fps <= 240)) throw new Error(`sim: fps must be in (0, 240], got ${this.fps}`);
    this.frameMs = 1000 / this.fps;
    this.startTimeMs = opts.startTimeMs ?? 1_000_000;
    this.heightM = opts.heightM ?? 2;
    this.spacingM = opts.spacingM ?? [2.2, 1.6];
    for (const [slot, lag] of Object.entries(opts.sceneLagMs ?? {})) {
      const at = parseSlotId(slot);
      if (!at || at.row >= opts.rows || at.col >= opts.cols)
        throw new Error(`sim: sceneLagMs key "${slot}" is not a slot of the ${opts.rows} × ${opts.cols} grid`);
      if (typeof lag !== 'number' || !Number.isFinite(lag) || Math.abs(lag) > 10_000)
        throw new Error(`sim: sceneLagMs.${slot} must be a number of ms in [-10000, 10000], got ${lag}`);
    }
    this.rand = mulberry32(opts.seed ?? 1);
    this.yawRand = mulberry32((opts.seed ?? 1) + 0x9e37);
    const model = opts.camera ?? DEFAULT_SIM_CAMERA;
    const omit = new Set(opts.omitSlots ?? []);
    const pe = opts.placementErrors;
    const peRand = mulberry32(((pe?.seed ?? opts.seed ?? 1) ^ 0x5bd1e995) >>> 0);
    for (let r = 0; r < opts.rows; r++)
      for (let c = 0; c < opts.cols; c++) {
        const slotId = slotIdOf(r, c);
        if (omit.has(slotId)) continue;
        const spread = opts.clockOffsetSpreadMs ?? 0;
        const nominal: [number, number, number] = [c * this.spacingM[0], -r * this.spacingM[1], this.heightM];
        let err = { yawDeg: 0, dxM: 0, dyM: 0 };
        if (pe?.perSlot?.[slotId]) err = pe.perSlot[slotId];
        else if (pe) {
          const maxYaw = pe.maxYawDeg ?? 1,
            maxPos = (pe.maxPositionM ?? 0.01) / Math.SQRT2;
          err = { yawDeg: (peRand() * 2 - 1) * maxYaw, dxM: (peRand() * 2 - 1) * maxPos, dyM: (peRand() * 2 - 1) * maxPos };
        }
        const cam: SimCamera = {
          cameraId: `sim-${slotId}`,
          slotId,
          row: r,
          col: c,
          positionM: [nominal[0] + err.dxM, nominal[1] + err.dyM, nominal[2]],
          yawRad: (err.yawDeg * Math.PI) / 180,
          nominalPositionM: nominal,
          model,
          paused: opts.startPaused ?? false,
          clockOffsetMs: spread ? (this.rand() * 2 - 1) * spread : 0,
          phaseMs: (opts.randomPhase ?? true) ? this.rand() * this.frameMs : 0,
          frameId: 0,
          lastStatusMs: -Infinity,
          statusDue: true,
        };
        this.cameras.push(cam);
        this.byId.set(cam.cameraId, cam);
      }
  }

  /** The grid to give the Coordinator / hub. */
  grid(): GridConfig {
    return { rows: this.opts.rows, cols: this.opts.cols, spacingM: [...this.spacingM], cameraHeightM: this.heightM };
  }

  /** TRUE `world ← camera` pose of a camera (R row-major, camera optical frame: x right, y down, z forward). */
  trueWorldFromCamera(cameraId: string): { R: number[]; t: [number, number, number] } {
    const cam = this.camera(cameraId);
    const c = Math.cos(cam.yawRad),
      s = Math.sin(cam.yawRad);
    // Rz(yaw) · diag(1, −1, −1)
    return { R: [c, s, 0, s, -c, 0, 0, 0, -1], t: [...cam.positionM] };
  }

  /**
   * True target positions in the hub's frame: the floor frame of the origin camera (`originSlot`, default r0c0) as it
   * really is, placed at its nominal position (the hub fixes the origin camera at its nominal pose).
   */
  truthInOriginFrame(timeMs: number, originSlot = 'r0c0'): ([number, number] | null)[] {
    const o = this.cameras.find((c) => c.slotId === originSlot);
    if (!o) throw new Error(`sim: no camera in ${originSlot}`);
    const c = Math.cos(o.yawRad),
      s = Math.sin(o.yawRad);
    return this.truth(timeMs).map((p) => {
      if (!p) return null;
      const dx = p[0] - o.positionM[0],
        dy = p[1] - o.positionM[1];
      return [c * dx + s * dy + o.nominalPositionM[0], -s * dx + c * dy + o.nominalPositionM[1]];
    });
  }

  /** A camera by its device id (`sim-r0c1`) or its slot (`r0c1`, as the Coordinator names it). */
  camera(id: string): SimCamera {
    const c = this.byId.get(id) ?? this.cameras.find((x) => x.slotId === id);
    if (!c) throw new Error(`sim: no camera ${id}`);
    return c;
  }

  /** Hub time of the start of the current frame. */
  get timeMs(): number {
    return this.startTimeMs + this.frame * this.frameMs;
  }
  get frameIndex(): number {
    return this.frame;
  }

  /** True target positions at hub time `timeMs` (null = hidden). */
  truth(timeMs: number): ([number, number] | null)[] {
    return this.opts.targets.map((t) => t.path((timeMs - this.startTimeMs) / 1000));
  }

  /** A camera obeys a hub command (from its next frame on); it reports its new state in a status message. */
  apply(id: string, message: Pause | Resume | { type: string }): void {
    const cam = this.camera(id);
    if (message.type === 'pause' && !cam.paused) {
      cam.paused = true;
      cam.statusDue = true;
    }
    if (message.type === 'resume' && cam.paused) {
      cam.paused = false;
      cam.statusDue = true;
    }
  }

  /** Advance one frame period; returns every message sent in it, sorted by hub receive time. */
  step(): SimMessage[] {
    const out: SimMessage[] = [];
    const t0 = this.timeMs;
    const statusEvery = this.opts.statusIntervalMs ?? 1000;
    const proc = this.opts.processingMs ?? 5;
    const net = this.opts.networkMs ?? 1;
    for (const cam of this.cameras) {
      const captureHubMs = t0 + cam.phaseMs;
      if (cam.statusDue || captureHubMs - cam.lastStatusMs >= statusEvery) {
        cam.statusDue = false;
        cam.lastStatusMs = captureHubMs;
        out.push({ cameraId: cam.cameraId, slotId: cam.slotId, receiveTimeMs: captureHubMs + net, message: this.status(cam) });
      }
      if (cam.paused) continue;
      out.push({
        cameraId: cam.cameraId,
        slotId: cam.slotId,
        receiveTimeMs: captureHubMs + proc + net,
        message: this.detect(cam, captureHubMs, proc),
      });
    }
    this.frame++;
    out.sort((a, b) => a.receiveTimeMs - b.receiveTimeMs);
    return out;
  }

  private status(cam: SimCamera): Status {
    return {
      type: 'status',
      state: cam.paused ? 'paused' : 'active',
      fps: cam.paused ? 0 : this.fps,
      msPerFrame: cam.paused ? 0 : (this.opts.processingMs ?? 5),
      resolution: { width: cam.model.width, height: cam.model.height },
      battery: { level: 0.8, charging: false },
    };
  }

  private gauss(rand: () => number = this.rand): number {
    const u = 1 - rand(),
      v = rand();
    return Math.sqrt(-2 * Math.log(u)) * Math.cos(2 * Math.PI * v);
  }

  /**
   * A detection with the geometry package's error model: σ_range = d·2σ/(a·√N) along the line of sight, σ_lat = d·σ·√(2/N)/f
   * across it (σ = edgeNoisePx, a = radius px, N = perimeter px, d = distance); stdM = √diag of that covariance.
   */
  private geometryTarget(cam: SimCamera, P: [number, number, number], rPx: number): DetectedTarget {
    const m = cam.model;
    const sigma = this.opts.edgeNoisePx ?? 0.3;
    const d = Math.hypot(P[0], P[1], P[2]);
    const N = Math.max(8, 2 * Math.PI * rPx);
    const sRange = (d * 2 * sigma) / (rPx * Math.sqrt(N));
    const sLat = (d * sigma * Math.sqrt(2 / N)) / Math.sqrt(m.fx * m.fy);
    const u: [number, number, number] = [P[0] / d, P[1] / d, P[2] / d];
    // Two unit vectors across the line of sight.
    const e1n = Math.hypot(u[2], u[0]);
    const e1: [number, number, number] = [u[2] / e1n, 0, -u[0] / e1n];
    const e2: [number, number, number] = [u[1] * e1[2] - u[2] * e1[1], u[2] * e1[0] - u[0] * e1[2], u[0] * e1[1] - u[1] * e1[0]];
    const g0 = this.gauss() * sRange,
      g1 = this.gauss() * sLat,
      g2 = this.gauss() * sLat;
    const pos: [number, number, number] = [0, 1, 2].map((k) => P[k] + g0 * u[k] + g1 * e1[k] + g2 * e2[k]) as [number, number, number];
    const std = [0, 1, 2].map((k) => Math.sqrt(sRange ** 2 * u[k] ** 2 + sLat ** 2 * (1 - u[k] ** 2))) as [number, number, number];
    const uu = (m.fx * pos[0]) / pos[2] + m.cx,
      vv = (m.fy * pos[1]) / pos[2] + m.cy;
    const ellipse = { cx: uu, cy: vv, a: rPx, b: rPx, angle: 0 };
    const t: DetectedTarget = {
      ellipse,
      u: uu,
      v: vv,
      positionCam: pos,
      normalCam: [0, 0, -1],
      stdM: std,
      edgeDistances: computeEdgeDistances(ellipse, m.width, m.height),
      score: 0.95,
    };
    if (this.opts.uncalibrated) {
      t.positionCam = null;
      t.stdM = null;
      t.normalCam = null;
    }
    return t;
  }

  /**
   * A coded target's id, and its heading as the phone reports it (`yaw`: the angle in the camera's image axes, x right,
   * y down, of its zero-phase direction): it faces its direction of travel, `headingRad` while still.
   */
  private coded(t: DetectedTarget, cam: SimCamera, index: number, sceneMs: number): DetectedTarget {
    const target = this.opts.targets[index];
    if (target.id === undefined) return t;
    t.id = target.id;
    const s = (sceneMs - this.startTimeMs) / 1000;
    const a = target.path(s - 0.02),
      b = target.path(s + 0.02);
    const moving = a && b && Math.hypot(b[0] - a[0], b[1] - a[1]) > 0.04 * 0.01;
    const h = moving ? Math.atan2(b[1] - a[1], b[0] - a[0]) : (target.headingRad ?? 0);
    // world direction → the camera frame of a downward camera yawed by yawRad (as for points in detect())
    const c = Math.cos(cam.yawRad),
      sn = Math.sin(cam.yawRad);
    const dx = Math.cos(h),
      dy = Math.sin(h);
    const noise = ((this.opts.yawNoiseDeg ?? 0.5) * Math.PI) / 180;
    t.yaw = Math.atan2(sn * dx - c * dy, c * dx + sn * dy) + noise * this.gauss(this.yawRand);
    return t;
  }

  /** What the phone in `cam` would report for a frame captured at hub time `captureHubMs`. */
  detect(cam: SimCamera, captureHubMs: number, processingMs: number): Detections {
    const m = cam.model;
    const noise = this.opts.noisePx ?? 0.1;
    const radiusM = (this.opts.outerDiameterM ?? 0.122) / 2;
    const targets: DetectedTarget[] = [];
    const sceneMs = captureHubMs - (this.opts.sceneLagMs?.[cam.slotId] ?? 0);
    const truth = this.truth(sceneMs);
    truth.forEach((p, i) => {
      if (!p) return;
      // Camera frame of a downward camera yawed by yawRad: x = c·dx + s·dy, y = s·dx − c·dy, z = height (marker on the floor).
      const dx = p[0] - cam.positionM[0],
        dy = p[1] - cam.positionM[1];
      const cy = Math.cos(cam.yawRad),
        sy = Math.sin(cam.yawRad);
      const x = cy * dx + sy * dy,
        y = sy * dx - cy * dy,
        z = cam.positionM[2];
      const rPx = (m.fx * radiusM) / z;
      const u0 = (m.fx * x) / z + m.cx,
        v0 = (m.fy * y) / z + m.cy;
      const margin = 2;
      if (u0 - rPx - margin < -0.5 || u0 + rPx + margin > m.width - 0.5 || v0 - rPx - margin < -0.5 || v0 + rPx + margin > m.height - 0.5)
        return;
      if (this.opts.missRate && this.rand() < this.opts.missRate) return;
      if (this.opts.noiseModel === 'geometry') {
        targets.push(this.coded(this.geometryTarget(cam, [x, y, z], rPx), cam, i, sceneMs));
        return;
      }
      const u = u0 + noise * this.gauss(),
        v = v0 + noise * this.gauss();
      const sLat = (z * Math.max(noise, 1e-3)) / m.fx;
      const sZ = (z * Math.max(noise, 1e-3)) / rPx;
      const zN = z + sZ * this.gauss();
      const ellipse = { cx: u, cy: v, a: rPx, b: rPx, angle: 0 };
      const t: DetectedTarget = {
        ellipse,
        u,
        v,
        positionCam: [((u - m.cx) * zN) / m.fx, ((v - m.cy) * zN) / m.fy, zN],
        normalCam: [0, 0, -1],
        stdM: [sLat, sLat, sZ],
        edgeDistances: computeEdgeDistances(ellipse, m.width, m.height),
        score: 0.95,
      };
      if (this.opts.uncalibrated) {
        t.positionCam = null;
        t.stdM = null;
        t.normalCam = null;
      }
      targets.push(this.coded(t, cam, i, sceneMs));
    });
    return {
      type: 'detections',
      frameId: cam.frameId++,
      captureTimeMs: captureHubMs + cam.clockOffsetMs,
      frameWidth: m.width,
      frameHeight: m.height,
      processingMs,
      targets,
    };
  }
}
