// The Coordinator's types: what it returns (commands, events, poses), what it reports (cameras, tracks), and the
// state its stages share (CoordCore). Cameras are named by their slot id, as on the wire.
import type { CameraModel, Detections, GridConfig, HandoffEventKind, Pause, Pose, Resume, Status, WorldFrame } from '@roundel/protocol';
import type { Pose3, Vec3 } from '@roundel/geometry';
import type { ClockSync } from './clock-sync.ts';
import type { IdVote } from './id-vote.ts';
import type { CameraLag, LagEstimator, LagView } from './lag.ts';
import type { Edge, Slot } from './grid.ts';
import type { CvState } from './kalman.ts';
import type { CoordinatorSettings, CoordinatorSettingsPatch } from './settings.ts';
import type { HeldView } from './reorder.ts';

/** A message for the camera in `slot`; send `message` as is. */
export interface CameraCommand {
  slot: string;
  message: Pause | Resume;
}

/** A decision or camera change. Wire form: toHandoffEvent(e). */
export interface CoordEvent {
  timeMs: number;
  kind: HandoffEventKind;
  /** Slot of the camera the event is about. */
  slot: string;
  reason: string;
  /** Targets the decision is about (may be empty). */
  targets: string[];
}

export interface StepResult {
  poses: Pose[];
  commands: CameraCommand[];
  events: CoordEvent[];
}

export type CoordCameraState = 'searching' | 'active' | 'paused' | 'offline';

export interface CameraStatus {
  slot: string;
  /** The slot is in the current grid (a camera whose slot a new grid dropped stays connected but unplaced). */
  placed: boolean;
  /** 'searching' = running with no target in view; 'active' = running with a target; 'paused'; 'offline' = silent for offlineTimeoutMs. */
  state: CoordCameraState;
  /** What the coordinator last told the camera (or what it reported). */
  commanded: 'active' | 'paused';
  /** State the camera itself last reported in `status`. */
  reportedState: Status['state'] | null;
  connected: boolean;
  fps?: number;
  msPerFrame?: number;
  battery?: Status['battery'];
  resolution?: Status['resolution'];
  worldFromCamera: Pose3 | null;
  targetsInView: number;
  targetIds: string[];
  /** Consecutive frames without a target. */
  misses: number;
  lastSeenMs: number | null;
  clockOffsetMs: number;
  /** How late its frames show the world behind the least late camera it overlaps with, ms ± std (null until measured); applied to its capture times. */
  lag: CameraLag | null;
  /** Where `lag` comes from: 'overlaps' (measured continuously), 'registration' (solved with the poses, until the overlaps measure it again). */
  lagSource?: 'overlaps' | 'registration';
  /** The lag corrects its capture times (a registered camera's, or one a registration solved; not a small or uncertain one). */
  lagApplied?: boolean;
}

export interface TrackInfo {
  targetId: string;
  /** Hub-voted marker ID (undefined: none confirmed yet, or a plain marker). */
  markerId?: number;
  confirmed: boolean;
  lost: boolean;
  hits: number;
  timeMs: number;
  position: Vec3;
  velocity: Vec3;
  covariance: number[];
  /** Slot of the camera that saw it last. */
  lastCamera: string;
  lastSeenMs: number;
}

export interface CoordinatorOptions {
  grid: GridConfig;
  settings?: CoordinatorSettingsPatch;
  /** Hub clock, ms (default Date.now); used by addCamera/removeCamera/setters for event times. */
  now?: () => number;
}

/**
 * The registration stage: sees every camera frame the pipeline processes, with the capture time association uses
 * before any lag correction (the camera's clock mapped to the hub's), in the camera's slot.
 */
export interface FrameStage {
  observe(slot: string, msg: Detections, captureHubMs: number): void;
}

/** An error the transport maps to a protocol error code. */
export class CoordinatorError extends Error {
  constructor(
    readonly code: 'unknownCamera' | 'unknownSlot' | 'badGrid' | 'badSettings' | 'badWorldFrame',
    message: string,
  ) {
    super(message);
    this.name = 'CoordinatorError';
  }
}

export interface InView {
  /** Last edge distances in px (the detections' edgeDistances), newest last, at most approachFrames + 1 each. */
  history: Record<Edge, number[]>;
  /** Centre of the target in the last frame, px (pixel-only targets are followed by it). */
  u: number;
  v: number;
  frameWidth: number;
  frameHeight: number;
}

export interface Camera {
  slot: string;
  model?: CameraModel;
  commanded: 'active' | 'paused';
  reportedState: Status['state'] | null;
  online: boolean;
  misses: number;
  lastMessageMs: number | null;
  inView: Map<Track, InView>;
  clock: ClockSync;
  fullClockSamples: boolean;
  status?: Status;
  lastCommandMs: number;
  /** Pixel-only targets in the last frame. */
  pixelInView: number;
  /** Lag given by a registration (applied until the overlaps measure one). */
  seededLag?: CameraLag;
}

/** One detection of the current frame while it is processed; yawWorld: the code's zero phase about world z, rad. */
export interface Det {
  z: Vec3 | null;
  r: Vec3;
  id?: number;
  conf?: number;
  yawWorld?: number;
  u: number;
  v: number;
  edges: Record<Edge, number>;
  track?: Track;
  duplicate?: boolean;
}

/** yaw: world heading of this view when its ID read agreed with the track's marker ID. */
export interface Measurement {
  slot: string;
  z: Vec3;
  r: Vec3;
  timeMs: number;
  yaw?: number;
}

export interface Track {
  /** Public id once confirmed (t1, t2, … or m<markerId>), internal id before. */
  id: string;
  /** The ID the track's vote settled on; changes only on overwhelming contrary evidence (IdVote.decide). */
  markerId?: number;
  vote: IdVote;
  /** Last published heading, rad, and the capture time of its reading. */
  yaw?: number;
  yawTimeMs: number;
  confirmed: boolean;
  hits: number;
  base: CvState | undefined;
  state: CvState;
  group: { timeMs: number; meas: Measurement[] };
  lastReceiveMs: number;
  /** Slot of the camera that saw it last ('' before its first view is kept). */
  lastSlot: string;
  lost: boolean;
  lostAtMs: number;
  /** Recovery ring reached so far (0 = none). */
  ring: number;
  /** A target seen only in pixels by one camera (no calibration, no positionCam): used for hand-off only, never published. */
  pixelOnly?: boolean;
  /** Tracks seen beside this one in a single camera frame: distinct markers, never merged (see associate). */
  apart?: WeakSet<Track>;
  /** Each camera's recent views of the track at their reported capture times (association follows them, see ownViewD2; lag.ts measures lags from them). */
  views?: Map<string, LagView[]>;
  /** The neighbour it headed into when it left a camera's view near their shared edge (kept running until a camera sees it). */
  incoming?: { slot: string; atMs: number };
  /** Views waiting for a later camera that still sees the track (reorder.ts), oldest first once released. */
  held?: HeldView[];
}

/** The state every stage reads and changes (the Coordinator holds one). */
export interface CoordCore {
  settingsValue: CoordinatorSettings;
  gridValue: GridConfig;
  worldFromGrid: Pose3 | undefined;
  worldFrameValue: WorldFrame | undefined;
  /** Registered `world ← camera` poses by slot. */
  registered: Map<string, Pose3>;
  slots: Map<string, Slot>;
  /** Cameras by slot. */
  cameras: Map<string, Camera>;
  trackList: Track[];
  /** Tracks by the slot that saw them last (association only looks at a camera's slot and the 8 around it). */
  tracksBySlot: Map<string, Set<Track>>;
  tracksByMarker: Map<number, Track>;
  nextTrackNumber: number;
  nextTentative: number;
  nextPixelTrack: number;
  /** Sum of pixelInView over online running cameras (a pixel-only target counts as found for start-up search). */
  pixelTargets: number;
  /** Every camera runs: the hand-off policy pauses none (holdAllCameras, while a registration collects). */
  holdAll: boolean;
  readonly now: () => number;
  readonly lag: LagEstimator;
  /** Lag applied to each camera's last frame, ms (its views are kept at reported times). */
  readonly lagInUse: Map<string, number>;
}

export const emptyResult = (): StepResult => ({ poses: [], commands: [], events: [] });
