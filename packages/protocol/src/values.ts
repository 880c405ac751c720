import { z } from 'zod';

// Shared value shapes that messages carry. Units are in the names; frames follow DESIGN.md (REP 103).

const finite = () => z.number();
const nonNegative = () => z.number().min(0);
const positive = () => z.number().positive();

/** Sane ranges of world-frame and grid values (m): offsets, translations and marker spans. */
export const WORLD_LIMITS = Object.freeze({ maxOffsetM: 1000, minMarkerSpanM: 0.01 });

/** Small tolerance for angle ranges so values computed in floating point at the boundary still pass. */
const ANGLE_EPS = 1e-9;

export const Vec2 = z.tuple([finite(), finite()]);
export type Vec2 = z.infer<typeof Vec2>;

export const Vec3 = z.tuple([finite(), finite(), finite()]);
export type Vec3 = z.infer<typeof Vec3>;

/** 3×3 matrix, row-major, 9 numbers. */
export const Mat3 = z.array(finite()).length(9);
export type Mat3 = z.infer<typeof Mat3>;

/** Rigid transform `{ R, t }` (R row-major 3×3): p_to = R · p_from + t, metres. */
export const Pose3 = z.object({ R: Mat3, t: Vec3 });
export type Pose3 = z.infer<typeof Pose3>;

/** Rigid transform in the floor plane: p_to = Rot(theta) · p_from + (tx, ty); radians, metres. */
export const Pose2 = z.object({ theta: finite(), tx: finite(), ty: finite() });
export type Pose2 = z.infer<typeof Pose2>;

/** Slot id by grid position: `r<row>c<col>`, zero-based; the origin camera is r0c0. */
export const SlotId = z.string().regex(/^r\d{1,2}c\d{1,2}$/, 'expected a slot id like r0c1');
export type SlotId = z.infer<typeof SlotId>;

export function slotId(row: number, col: number): SlotId {
  if (!Number.isInteger(row) || row < 0 || row > 99) throw new RangeError(`slotId: row must be an integer 0..99, got ${row}`);
  if (!Number.isInteger(col) || col < 0 || col > 99) throw new RangeError(`slotId: col must be an integer 0..99, got ${col}`);
  return `r${row}c${col}`;
}

/** Parses `r2c3` → { row: 2, col: 3 }; null when the text is not a slot id. */
export function parseSlotId(id: string): { row: number; col: number } | null {
  const m = /^r(\d{1,2})c(\d{1,2})$/.exec(id);
  return m ? { row: Number(m[1]), col: Number(m[2]) } : null;
}

/** Target (track) id as published in poses and in ROS topics `/roundel/<targetId>/pose`; the hub uses t0, t1, …. */
export const TargetId = z.string().regex(/^[A-Za-z0-9_]{1,64}$/, 'expected 1-64 letters, digits or _');
export type TargetId = z.infer<typeof TargetId>;

/** Camera device id chosen by the phone (kept in its storage) so a reconnect gets its slot back. */
export const DeviceId = z.string().min(1).max(128);
export type DeviceId = z.infer<typeof DeviceId>;

/** Secret the hub gives a deviceId at its first join (base64url); the phone keeps it and proves with it that the deviceId is its own. */
export const DeviceSecret = z.string().regex(/^[A-Za-z0-9_-]{16,128}$/, 'expected 16-128 base64url characters');
export type DeviceSecret = z.infer<typeof DeviceSecret>;

/** Ellipse in pixels: centre (cx, cy), semi-axes a >= b > 0, angle of the a axis from +u toward +v in (-pi/2, pi/2]. */
export const Ellipse = z
  .object({
    cx: finite(),
    cy: finite(),
    a: positive(),
    b: positive(),
    angle: z
      .number()
      .min(-Math.PI / 2 - ANGLE_EPS)
      .max(Math.PI / 2 + ANGLE_EPS),
  })
  .refine((e) => e.a >= e.b * (1 - 1e-9), { message: 'expected b <= a', path: ['b'] });
export type Ellipse = z.infer<typeof Ellipse>;

/** OpenCV pinhole model + 5-coefficient distortion (k1, k2, p1, p2, k3); pixels, origin top-left, pixel centres at integers. */
export const CameraModel = z.object({
  width: z.number().int().min(16).max(16384),
  height: z.number().int().min(16).max(16384),
  fx: z.number().min(1).max(1e6),
  fy: z.number().min(1).max(1e6),
  cx: z.number().min(-1e5).max(1e5),
  cy: z.number().min(-1e5).max(1e5),
  k1: z.number().min(-100).max(100),
  k2: z.number().min(-1000).max(1000),
  p1: z.number().min(-1).max(1),
  p2: z.number().min(-1).max(1),
  k3: z.number().min(-10000).max(10000),
});
export type CameraModel = z.infer<typeof CameraModel>;

/** A calibration result: the camera model plus reprojection RMS (px), the number of views used and when it was made (ISO 8601). */
export const Calibration = CameraModel.extend({
  rms: z.number().min(0).max(100),
  views: z.number().int().min(1).max(10000),
  createdAt: z.iso.datetime({ offset: true }),
});
export type Calibration = z.infer<typeof Calibration>;

/** Frame size in pixels. */
export const Resolution = z.object({ width: z.number().int().min(1).max(16384), height: z.number().int().min(1).max(16384) });
export type Resolution = z.infer<typeof Resolution>;

export const Battery = z.object({ level: z.number().min(0).max(1), charging: z.boolean() });
export type Battery = z.infer<typeof Battery>;

// ---- Settings. Each has a full schema (every field required), a patch schema (every field optional,
// no defaults, for setSettings) and a DEFAULT_* object. `XSettings.parse({})` is NOT valid; use withDefaults.

const handoffShape = {
  /** Resume a neighbour when a target is closer than this fraction of the frame to the shared edge. Default 0.15. */
  edgeThreshold: z.number().min(0).max(0.5),
  /** Consecutive frames the edge distance must shrink before the neighbour resumes. Default 3. */
  approachFrames: z.number().int().min(1).max(1000),
  /** Consecutive frames without a target before a camera is paused (only while another camera is active). Default 15. */
  pauseAfterMisses: z.number().int().min(1).max(100000),
  /** A target unseen by every camera for this long is lost; recovery starts. Default 1000 ms. */
  lostTimeoutMs: z.number().min(0).max(3_600_000),
  /** During recovery, resume one more ring of neighbours every this many ms. Default 2000 ms. */
  recoverWidenMs: z.number().min(0).max(3_600_000),
  /** Which slots count as neighbours: 4 (shared edges) or 8 (edges and corners). Default 8. */
  neighbourhood: z.union([z.literal(4), z.literal(8)]),
  /** Never pause below this many active cameras. Default 1. */
  minActiveCameras: z.number().int().min(1).max(10000),
};
export const HandoffSettings = z.object(handoffShape);
export type HandoffSettings = z.infer<typeof HandoffSettings>;
export const HandoffSettingsPatch = z.object(handoffShape).partial();
export type HandoffSettingsPatch = z.infer<typeof HandoffSettingsPatch>;
export const DEFAULT_HANDOFF_SETTINGS: HandoffSettings = Object.freeze({
  edgeThreshold: 0.15,
  approachFrames: 3,
  pauseAfterMisses: 15,
  lostTimeoutMs: 1000,
  recoverWidenMs: 2000,
  neighbourhood: 8,
  minActiveCameras: 1,
});

const detectorShape = {
  /** Outer diameter of the black ring, metres. Default 0.122. */
  outerDiameterM: z.number().min(0.005).max(10),
  /** Diameter of the white inner disc, metres. Default 0.050. */
  innerDiameterM: z.number().min(0.001).max(10),
  /** Cap on targets per frame: the detector stops there and the hub uses at most this many of a frame (the best scored). Default 64. */
  maxTargets: z.number().int().min(1).max(1000),
  /** Start the search where targets were last seen. Default true. */
  track: z.boolean(),
  /** Full-frame search every N frames even when all tracked targets were found. Default 10. */
  fullScanEvery: z.number().int().min(1).max(10000),
  /** Smallest ring (outer segment) in pixels that counts as a candidate. Default 20. */
  minOuterPixels: z.number().int().min(1).max(100_000_000),
  /** Edge-localisation noise (1 sigma, px) used to predict stdM. Default 0.1. */
  pixelNoisePx: z.number().min(0).max(100),
  /** Ideal capture size requested with getUserMedia. Default 1280 × 720. */
  idealWidth: z.number().int().min(16).max(16384),
  idealHeight: z.number().int().min(16).max(16384),
  /** Frame-rate cap while active, frames per second. Default 30. */
  maxFps: z.number().min(1).max(240),
  /** Bits of the marker ID code around the ring, as printed (`npm run id-set -- --bits N --hamming D`); 3..12 (12 bits
   * already give 335 IDs, and more bits need larger rings to read). Default 8. */
  idBits: z.number().int().min(3).max(12),
  /** Minimum Hamming distance of the printed ID set: 8 bits → 1: 30 IDs, 2: 16 IDs. Default 1. */
  idMinHamming: z.number().int().min(1).max(12),
};
type DetectorFields = { innerDiameterM?: number; outerDiameterM?: number; idBits?: number; idMinHamming?: number };
const innerSmaller = (s: DetectorFields) =>
  s.innerDiameterM === undefined || s.outerDiameterM === undefined || s.innerDiameterM < s.outerDiameterM;
const innerSmallerIssue = { message: 'expected innerDiameterM < outerDiameterM', path: ['innerDiameterM'] };
const hammingFits = (s: DetectorFields) => s.idBits === undefined || s.idMinHamming === undefined || s.idMinHamming <= s.idBits;
const hammingFitsIssue = { message: 'expected idMinHamming <= idBits', path: ['idMinHamming'] };
export const DetectorSettings = z.object(detectorShape).refine(innerSmaller, innerSmallerIssue).refine(hammingFits, hammingFitsIssue);
export type DetectorSettings = z.infer<typeof DetectorSettings>;
/** No cross-field checks here: the hub merges a patch into the current settings and answers `badSettings` when the result fails DetectorSettings. */
export const DetectorSettingsPatch = z.object(detectorShape).partial();
export type DetectorSettingsPatch = z.infer<typeof DetectorSettingsPatch>;
export const DEFAULT_DETECTOR_SETTINGS: DetectorSettings = Object.freeze({
  outerDiameterM: 0.122,
  innerDiameterM: 0.05,
  maxTargets: 64,
  track: true,
  fullScanEvery: 10,
  minOuterPixels: 20,
  pixelNoisePx: 0.1,
  idealWidth: 1280,
  idealHeight: 720,
  maxFps: 30,
  idBits: 8,
  idMinHamming: 1,
});

const fusionShape = {
  /** Detections of one target from different cameras closer than this (world, m) are fused. Default 0.15. */
  matchRadiusM: z.number().min(0).max(100),
  /** Detections whose capture times (hub clock) differ by less than this are simultaneous. Default 20 ms. */
  simultaneityMs: z.number().min(0).max(10000),
  /** Kalman process noise: white acceleration, 1 sigma, m/s². Default 2. */
  accelNoiseMps2: z.number().min(0).max(1000),
  /** A track not updated for this long is dropped. Default 5000 ms. */
  dropTrackAfterMs: z.number().min(0).max(86_400_000),
};
export const FusionSettings = z.object(fusionShape);
export type FusionSettings = z.infer<typeof FusionSettings>;
export const FusionSettingsPatch = z.object(fusionShape).partial();
export type FusionSettingsPatch = z.infer<typeof FusionSettingsPatch>;
export const DEFAULT_FUSION_SETTINGS: FusionSettings = Object.freeze({
  matchRadiusM: 0.15,
  simultaneityMs: 20,
  accelNoiseMps2: 2,
  dropTrackAfterMs: 5000,
});

/** What a camera needs: sent in `welcome` (camera) and in `settings`. */
export const CameraSettings = z.object({ detector: DetectorSettings, handoff: HandoffSettings });
export type CameraSettings = z.infer<typeof CameraSettings>;

/** Every run-time setting of the hub; sent to the dashboard in `config`. */
export const HubSettings = z.object({ detector: DetectorSettings, handoff: HandoffSettings, fusion: FusionSettings });
export type HubSettings = z.infer<typeof HubSettings>;

export const DEFAULT_HUB_SETTINGS: HubSettings = Object.freeze({
  detector: DEFAULT_DETECTOR_SETTINGS,
  handoff: DEFAULT_HANDOFF_SETTINGS,
  fusion: DEFAULT_FUSION_SETTINGS,
});

/** Fills missing fields of a settings group from its defaults, e.g. withDefaults(DEFAULT_HANDOFF_SETTINGS, patch). */
export function withDefaults<T extends object>(defaults: T, patch: Partial<T> | undefined): T {
  const out = { ...defaults };
  if (patch) for (const [k, v] of Object.entries(patch)) if (v !== undefined) (out as Record<string, unknown>)[k] = v;
  return out;
}

// ---- Grid, slots, world frame.

/**
 * Grid of rows × cols camera slots. Slot r<i>c<j> sits at (j·spacingM[0], −i·spacingM[1]) in the origin camera's
 * floor frame (x along image u, y along image −v) unless `offsetsM` gives it explicitly (metres, floor plane).
 */
export const GridConfig = z
  .object({
    rows: z.number().int().min(1).max(32),
    cols: z.number().int().min(1).max(32),
    spacingM: z.tuple([z.number().min(0).max(1000), z.number().min(0).max(1000)]).optional(),
    /** Per-slot floor offsets, each coordinate within ±WORLD_LIMITS.maxOffsetM. */
    offsetsM: z
      .record(
        SlotId,
        z.tuple([
          z.number().min(-WORLD_LIMITS.maxOffsetM).max(WORLD_LIMITS.maxOffsetM),
          z.number().min(-WORLD_LIMITS.maxOffsetM).max(WORLD_LIMITS.maxOffsetM),
        ]),
      )
      .optional(),
    /** Height of the cameras' centres above the floor, metres, when all are mounted alike (optional). */
    cameraHeightM: z.number().min(0).max(1000).optional(),
  })
  .refine((g) => g.spacingM !== undefined || g.offsetsM !== undefined, {
    message: 'expected spacingM or offsetsM',
    path: ['spacingM'],
  })
  .refine(
    (g) =>
      !g.offsetsM ||
      Object.keys(g.offsetsM).every((id) => {
        const s = parseSlotId(id);
        return s !== null && s.row < g.rows && s.col < g.cols;
      }),
    { message: 'expected offsetsM keys inside rows × cols', path: ['offsetsM'] },
  );
export type GridConfig = z.infer<typeof GridConfig>;

/** Every slot id of a grid, row-major (r0c0, r0c1, …). */
export function gridSlotIds(grid: GridConfig): SlotId[] {
  const out: SlotId[] = [];
  for (let r = 0; r < grid.rows; r++) for (let c = 0; c < grid.cols; c++) out.push(slotId(r, c));
  return out;
}

/** Floor offset of a slot from the origin camera, metres: explicit offsetsM, else (col·sx, −row·sy). */
export function slotOffsetM(grid: GridConfig, slot: string): [number, number] {
  const explicit = grid.offsetsM?.[slot];
  if (explicit) return [explicit[0], explicit[1]];
  const p = parseSlotId(slot);
  if (!p) throw new Error(`slotOffsetM: ${JSON.stringify(slot)} is not a slot id like r0c1`);
  const [sx, sy] = grid.spacingM ?? [0, 0];
  return [p.col * sx, -p.row * sy];
}

/**
 * The world frame (floor z = 0, z up). `originCamera`: the origin slot's floor footprint (default);
 * `fourMarkers`: four targets at (0,0), (1,0), (0,1), (1,1) scaled by sizeM; `manual`: `transform` as given.
 * `transform` maps the origin camera's floor frame into the world frame; the hub fills it in.
 */
export const WorldFrame = z.object({
  source: z.enum(['originCamera', 'fourMarkers', 'manual']),
  originSlot: SlotId,
  sizeM: z
    .tuple([
      z.number().min(WORLD_LIMITS.minMarkerSpanM).max(WORLD_LIMITS.maxOffsetM),
      z.number().min(WORLD_LIMITS.minMarkerSpanM).max(WORLD_LIMITS.maxOffsetM),
    ])
    .optional(),
  targetIds: z.tuple([TargetId, TargetId, TargetId, TargetId]).optional(),
  /** |theta| ≤ 2π rad, |tx|, |ty| ≤ WORLD_LIMITS.maxOffsetM. */
  transform: z
    .object({
      theta: z
        .number()
        .min(-2 * Math.PI - ANGLE_EPS)
        .max(2 * Math.PI + ANGLE_EPS),
      tx: z.number().min(-WORLD_LIMITS.maxOffsetM).max(WORLD_LIMITS.maxOffsetM),
      ty: z.number().min(-WORLD_LIMITS.maxOffsetM).max(WORLD_LIMITS.maxOffsetM),
    })
    .optional(),
});
export type WorldFrame = z.infer<typeof WorldFrame>;

/** One slot of the grid as the dashboard sees it. `joinUrl` carries a signed join token (admin only). */
export const SlotInfo = z.object({
  slot: SlotId,
  offsetM: Vec2,
  /** Camera pose in the world: p_world = R · p_camera + t. */
  worldFromCamera: Pose3.nullable(),
  deviceId: DeviceId.nullable(),
  joinUrl: z.string().max(2048).optional(),
});
export type SlotInfo = z.infer<typeof SlotInfo>;

// ---- Hub state published to consumers.

export const CameraState = z.enum(['searching', 'active', 'paused', 'offline', 'uncalibrated']);
export type CameraState = z.infer<typeof CameraState>;

/** A fused, filtered target pose in the world frame (hub clock). */
export const Pose = z.object({
  targetId: TargetId,
  /** World position, metres. */
  position: Vec3,
  /** World velocity, m/s. */
  velocity: Vec3,
  /** Position covariance, m², 3×3 row-major. */
  covariance: Mat3,
  /** Slots whose detections contributed to this update. */
  cameras: z.array(SlotId).max(1024),
  /** Capture (hub clock) → publication, milliseconds. */
  latencyMs: nonNegative(),
  /** Heading about world z, radians: direction of the coded marker's zero phase (start of its canonical bit 0) in the world xy plane, from +x toward +y. Only for tracks with a decoded marker ID. */
  yaw: finite().optional(),
  /** Decoded marker ID of the track, voted by the hub over recent frames and cameras (targetId is then `m<markerId>`). */
  markerId: z.number().int().min(0).max(1_000_000).optional(),
  /** Share of the track's recent ID votes (confidence-weighted) that agree with markerId, 0..1. */
  idConfidence: z.number().min(0).max(1).optional(),
  /** Hub-clock time of the estimate, ms since the epoch (defaults to the message's timeMs). */
  timeMs: finite().optional(),
});
export type Pose = z.infer<typeof Pose>;

/** One camera as the hub sees it. */
export const CameraInfo = z.object({
  deviceId: DeviceId,
  slot: SlotId.nullable(),
  name: z.string().max(128).optional(),
  state: CameraState,
  connected: z.boolean(),
  fps: nonNegative().optional(),
  msPerFrame: nonNegative().optional(),
  battery: Battery.optional(),
  resolution: Resolution.optional(),
  calibration: Calibration.nullable(),
  worldFromCamera: Pose3.nullable(),
  /** Targets in view in its last processed frame (as the hub tracks them; 0 while it is paused or offline). */
  targetsInView: z.number().int().min(0),
  /** Hub-clock time of the last message from this camera, ms since the epoch. */
  lastSeenMs: finite().nullable(),
  /** Its last `deviceReport`: fps and ms per frame by resolution. */
  deviceReport: z
    .object({
      results: z
        .array(z.object({ width: z.number().int().min(1), height: z.number().int().min(1), fps: nonNegative(), msPerFrame: nonNegative() }))
        .max(64),
      userAgent: z.string().max(512).optional(),
      receivedMs: finite(),
    })
    .optional(),
  /** Clock sync: offset = hub − camera clock (ms), round trip of the best sample (ms, null with one-way bounds only), drift of the offset (ms per minute, null until known). */
  clock: z
    .object({
      offsetMs: finite(),
      rttMs: nonNegative().nullable(),
      driftMsPerMin: finite().nullable(),
      samples: z.number().int().min(0),
    })
    .optional(),
  /** It had a calibration (at some resolution) but has none at the one it streams now. */
  calibrationLost: z.boolean().optional(),
  /**
   * How late its frames show the world behind the least late camera it overlaps with (ms, ± standard deviation): from
   * views of a moving target in the overlaps, or solved with its registration (`source`); absent until there is one.
   * `corrected`: the hub takes it off the camera's capture times (once the camera is registered, and the lag is
   * clearly above noise); otherwise it is only shown.
   */
  lag: z
    .object({
      ms: finite(),
      stdMs: nonNegative(),
      source: z.enum(['overlaps', 'registration']).optional(),
      corrected: z.boolean().optional(),
    })
    .optional(),
});
export type CameraInfo = z.infer<typeof CameraInfo>;

export const HandoffEventKind = z.enum(['pause', 'resume', 'join', 'leave', 'lost', 'recovered', 'renamed']);
export type HandoffEventKind = z.infer<typeof HandoffEventKind>;

/** One hand-off decision or camera change, for the dashboard's timeline. */
export const HandoffEvent = z.object({
  /** Hub clock, ms since the epoch. */
  timeMs: finite(),
  kind: HandoffEventKind,
  /** Slot id (or deviceId when it has no slot). */
  camera: z.string().min(1).max(128),
  targetId: TargetId.optional(),
  /** `renamed` only: the track's id from now on (`targetId` is the one it had; stop drawing that one). */
  renamedTo: TargetId.optional(),
  reason: z.string().max(500),
});
export type HandoffEvent = z.infer<typeof HandoffEvent>;
