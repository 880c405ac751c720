// The simulator's vocabulary: targets, options, virtual cameras and the messages they send.
import type { CameraModel, Detections, GridConfig, Status } from '@roundel/protocol';
import type { Path } from './paths.ts';

export interface SimTarget {
  path: Path;
  /** Marker id the phone would decode (omit for plain roundels). */
  id?: number;
  /**
   * A coded marker's heading on the floor, world radians: it faces its direction of travel, and this while it stands
   * still (default 0). The phone reports it as the detection's `yaw` (with `yawNoiseDeg`); plain roundels have none.
   */
  headingRad?: number;
}

export interface SimOptions {
  rows: number;
  cols: number;
  /** Distance between neighbouring cameras [x, y], metres (default [2.2, 1.6]: 0.36 m / 0.32 m overlap with the default camera). */
  spacingM?: [number, number];
  /** Camera height above the floor, metres (default 2). */
  heightM?: number;
  /** Camera model of every camera (default 640 × 480, f = 500 px, no distortion: 2.56 m × 1.92 m footprint at 2 m). */
  camera?: CameraModel;
  targets: SimTarget[];
  /** Frames per second of each running camera (default 30). */
  fps?: number;
  /** 1-sigma pixel noise on the centre (default 0.1 px). */
  noisePx?: number;
  /** 1-sigma noise of a coded marker's reported heading (`yaw`), degrees (default 0.5). */
  yawNoiseDeg?: number;
  /** Marker outer diameter, metres (default 0.122). */
  outerDiameterM?: number;
  /** Per-frame probability that a visible target is missed (default 0). */
  missRate?: number;
  /** Camera clocks are offset from the hub by up to ± this, ms (default 0 = synchronised). */
  clockOffsetSpreadMs?: number;
  /** Frames of different cameras are captured at random phases within a frame (default true). */
  randomPhase?: boolean;
  /** Processing time per frame, ms (default 5), and network delay camera → hub, ms (default 1). */
  processingMs?: number;
  networkMs?: number;
  /** Paused cameras send `status` this often, ms (default 1000). */
  statusIntervalMs?: number;
  /** Hub clock at t = 0, ms (default 1_000_000). */
  startTimeMs?: number;
  seed?: number;
  /** Cameras report no camera-frame position (positionCam/stdM null), as an uncalibrated phone does (default false). */
  uncalibrated?: boolean;
  /** Cameras start paused instead of searching (default false). */
  startPaused?: boolean;
  /** Slots left empty (no camera). */
  omitSlots?: string[];
  /**
   * Unknown placement errors: each camera's TRUE pose differs from the nominal grid by a yaw (about the vertical) and a
   * floor offset; detections are rendered from the true poses while grid() stays nominal. Random (own seed) unless
   * `perSlot` gives them.
   */
  placementErrors?: {
    maxYawDeg?: number;
    maxPositionM?: number;
    seed?: number;
    perSlot?: Record<string, { yawDeg: number; dxM: number; dyM: number }>;
  };
  /**
   * 'simple' (default): centre pixel noise `noisePx`, range noise from the marker's size. 'geometry': the detector's
   * predicted-error model (@roundel/geometry ellipseToPose stdM) with `edgeNoisePx` per edge pixel — range and bearing
   * errors grow with the distance, so off-centre (oblique) views are worse; stdM reports the same prediction.
   */
  noiseModel?: 'simple' | 'geometry';
  /** 1-σ noise of each edge pixel for noiseModel 'geometry' (default 0.3 px). */
  edgeNoisePx?: number;
  /**
   * Per slot: its frames show the world this many ms before the capture time they report (a camera whose timestamps run
   * late: a pipeline latency the phone does not know of, or a fake camera's file player that fell behind).
   */
  sceneLagMs?: Record<string, number>;
}

export interface SimCamera {
  cameraId: string;
  slotId: string;
  row: number;
  col: number;
  /** TRUE world position of the camera centre; the camera looks straight down (image u = world x, image v = world −y, rotated by yawRad). */
  positionM: [number, number, number];
  /** TRUE yaw about the vertical, radians (0 = nominal orientation). */
  yawRad: number;
  /** Position the grid (the hub) assumes. */
  nominalPositionM: [number, number, number];
  model: CameraModel;
  paused: boolean;
  clockOffsetMs: number;
  phaseMs: number;
  frameId: number;
  lastStatusMs: number;
  statusDue: boolean;
}

/** One message a virtual camera sends, with the hub time at which the hub receives it. */
export interface SimMessage {
  cameraId: string;
  slotId: string;
  receiveTimeMs: number;
  message: Detections | Status;
}

export const DEFAULT_SIM_CAMERA: CameraModel = Object.freeze({
  width: 640,
  height: 480,
  fx: 500,
  fy: 500,
  cx: 319.5,
  cy: 239.5,
  k1: 0,
  k2: 0,
  p1: 0,
  p2: 0,
  k3: 0,
});
