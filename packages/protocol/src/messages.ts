import { z } from 'zod';
import { ErrorCode } from './error-codes.ts';
import {
  Battery,
  Calibration,
  CameraInfo,
  CameraSettings,
  DetectorSettingsPatch,
  DeviceId,
  DeviceSecret,
  Ellipse,
  FusionSettingsPatch,
  GridConfig,
  HandoffEvent,
  HandoffSettingsPatch,
  HubSettings,
  Pose,
  Pose3,
  Resolution,
  SlotId,
  SlotInfo,
  TargetId,
  Vec2,
  Vec3,
  WorldFrame,
} from './values.ts';

// Every wire message. Order here = order in SPEC.md. Fields are documented there.

export const Role = z.enum(['camera', 'dashboard', 'robot']);
export type Role = z.infer<typeof Role>;

const timeMs = () => z.number();
const requestId = () => z.string().max(64).optional();

// ---------------------------------------------------------------- any client → hub

export const Hello = z.object({
  type: z.literal('hello'),
  protocolVersion: z.number().int().min(0),
  role: Role,
  // May be empty so the hub can answer badToken rather than badMessage.
  token: z.string().max(2048),
  deviceId: DeviceId.optional(),
  /** Camera: the secret the hub gave this deviceId in its first `welcome`; needed to reclaim its slot or replace its older connection. */
  deviceSecret: DeviceSecret.optional(),
  slot: SlotId.optional(),
  name: z.string().max(128).optional(),
  capabilities: z.array(z.string().max(64)).max(64).optional(),
});
export type Hello = z.infer<typeof Hello>;

export const Ping = z.object({
  type: z.literal('ping'),
  /** Sender's clock, ms. */
  clientTimeMs: timeMs(),
  /** The sender's previous ping exchange: its send time, the pong's serverTimeMs and its receive time (sender clock), so the hub gets all four NTP timestamps. */
  lastPong: z.object({ clientSendMs: timeMs(), serverTimeMs: timeMs(), clientReceiveMs: timeMs() }).optional(),
});
export type Ping = z.infer<typeof Ping>;

// ---------------------------------------------------------------- camera → hub

export const EdgeDistances = z.object({
  left: z.number(),
  right: z.number(),
  top: z.number(),
  bottom: z.number(),
});
export type EdgeDistances = z.infer<typeof EdgeDistances>;

/**
 * Distances (px) from the ellipse's axis-aligned extent to the frame edges, with the frame covering
 * [-0.5, width - 0.5] × [-0.5, height - 0.5] (pixel centres at integers). Negative when the ellipse crosses an edge.
 * The hub compares them with edgeThreshold × frameWidth (left/right) or × frameHeight (top/bottom).
 */
export function computeEdgeDistances(
  ellipse: { cx: number; cy: number; a: number; b: number; angle: number },
  frameWidth: number,
  frameHeight: number,
): EdgeDistances {
  const c = Math.cos(ellipse.angle);
  const s = Math.sin(ellipse.angle);
  const halfU = Math.sqrt(ellipse.a * ellipse.a * c * c + ellipse.b * ellipse.b * s * s);
  const halfV = Math.sqrt(ellipse.a * ellipse.a * s * s + ellipse.b * ellipse.b * c * c);
  return {
    left: ellipse.cx - halfU + 0.5,
    right: frameWidth - 0.5 - (ellipse.cx + halfU),
    top: ellipse.cy - halfV + 0.5,
    bottom: frameHeight - 0.5 - (ellipse.cy + halfV),
  };
}

export const DetectedTarget = z.object({
  ellipse: Ellipse,
  u: z.number(),
  v: z.number(),
  positionCam: Vec3.nullable(),
  normalCam: Vec3.nullable(),
  stdM: z.tuple([z.number().min(0), z.number().min(0), z.number().min(0)]).nullable(),
  edgeDistances: EdgeDistances,
  score: z.number().min(0).max(1),
  /** Decoded marker ID (absent = unknown or not decoded). */
  id: z.number().int().min(0).max(1_000_000).optional(),
  /** Confidence of the ID read, 0..1. */
  idConfidence: z.number().min(0).max(1).optional(),
  /** Direction of the code's zero phase in the marker plane, rad, from x' = camera x projected onto the plane toward y' = x' × normalCam (normalCam toward the camera); image angle atan2(dv, du) when normalCam is null. */
  yaw: z.number().optional(),
});
export type DetectedTarget = z.infer<typeof DetectedTarget>;

export const Detections = z.object({
  type: z.literal('detections'),
  frameId: z.number().int().min(0),
  captureTimeMs: timeMs(),
  frameWidth: z.number().int().min(1).max(16384),
  frameHeight: z.number().int().min(1).max(16384),
  processingMs: z.number().min(0),
  targets: z.array(DetectedTarget).max(1000),
});
export type Detections = z.infer<typeof Detections>;

export const Status = z.object({
  type: z.literal('status'),
  state: z.enum(['active', 'paused', 'searching']),
  fps: z.number().min(0),
  msPerFrame: z.number().min(0),
  resolution: Resolution,
  battery: Battery.optional(),
});
export type Status = z.infer<typeof Status>;

export const CalibrationMessage = z.object({
  type: z.literal('calibration'),
  calibration: Calibration,
});
export type CalibrationMessage = z.infer<typeof CalibrationMessage>;

export const DeviceReport = z.object({
  type: z.literal('deviceReport'),
  results: z
    .array(
      z.object({ width: z.number().int().min(1), height: z.number().int().min(1), fps: z.number().min(0), msPerFrame: z.number().min(0) }),
    )
    .max(64),
  userAgent: z.string().max(512).optional(),
});
export type DeviceReport = z.infer<typeof DeviceReport>;

// ---------------------------------------------------------------- dashboard / robot → hub

export const Subscribe = z.object({
  type: z.literal('subscribe'),
  targets: z.union([z.literal('all'), z.array(TargetId).max(1000)]),
  streams: z
    .array(z.enum(['poses', 'cameras', 'events']))
    .max(3)
    .optional(),
});
export type Subscribe = z.infer<typeof Subscribe>;

export const SetGrid = z.object({ type: z.literal('setGrid'), requestId: requestId(), grid: GridConfig });
export type SetGrid = z.infer<typeof SetGrid>;

export const MoveCamera = z.object({ type: z.literal('moveCamera'), requestId: requestId(), deviceId: DeviceId, slot: SlotId });
export type MoveCamera = z.infer<typeof MoveCamera>;

export const SetSettings = z.object({
  type: z.literal('setSettings'),
  requestId: requestId(),
  handoff: HandoffSettingsPatch.optional(),
  detector: DetectorSettingsPatch.optional(),
  fusion: FusionSettingsPatch.optional(),
});
export type SetSettings = z.infer<typeof SetSettings>;

export const SetWorldFrame = z.object({ type: z.literal('setWorldFrame'), requestId: requestId(), worldFrame: WorldFrame });
export type SetWorldFrame = z.infer<typeof SetWorldFrame>;

export const Recording = z.object({
  type: z.literal('recording'),
  requestId: requestId(),
  action: z.enum(['start', 'stop']),
  formats: z
    .array(z.enum(['csv', 'mcap']))
    .min(1)
    .max(2)
    .optional(),
});
export type Recording = z.infer<typeof Recording>;

/** Automatic registration ("wanding"): start collecting simultaneous views of a marker in the overlaps. */
export const StartRegistration = z.object({
  type: z.literal('startRegistration'),
  requestId: requestId(),
  /** Slots to register (default every slot with a camera); the origin camera r0c0 stays fixed. */
  slots: z.array(SlotId).max(1024).optional(),
  minPairs: z.number().int().min(3).max(1_000_000).optional(),
  minSpreadM: z.number().min(0).max(100).optional(),
});
export type StartRegistration = z.infer<typeof StartRegistration>;

/** Store the current registration result as the slots' registered poses. */
export const AcceptRegistration = z.object({ type: z.literal('acceptRegistration'), requestId: requestId() });
export type AcceptRegistration = z.infer<typeof AcceptRegistration>;

export const CancelRegistration = z.object({ type: z.literal('cancelRegistration'), requestId: requestId() });
export type CancelRegistration = z.infer<typeof CancelRegistration>;

/** A new join token (and QR code) for one slot, or for `any`; the old one is refused from now on. */
export const RotateJoinToken = z.object({
  type: z.literal('rotateJoinToken'),
  requestId: requestId(),
  slot: z.union([SlotId, z.literal('any')]),
});
export type RotateJoinToken = z.infer<typeof RotateJoinToken>;

/** A new read token; robots and rosbridge clients holding the old one are disconnected and refused. */
export const RotateReadToken = z.object({ type: z.literal('rotateReadToken'), requestId: requestId() });
export type RotateReadToken = z.infer<typeof RotateReadToken>;

// ---------------------------------------------------------------- hub → any client

export const Welcome = z.object({
  type: z.literal('welcome'),
  protocolVersion: z.number().int().min(0),
  role: Role,
  sessionId: z.string().min(1).max(128),
  serverTimeMs: timeMs(),
  slot: SlotId.optional(),
  settings: CameraSettings.optional(),
  calibration: Calibration.optional(),
  /** Camera, first join of its deviceId only: keep it in the phone's storage and send it in every later `hello`. */
  deviceSecret: DeviceSecret.optional(),
});
export type Welcome = z.infer<typeof Welcome>;

export const ErrorMessage = z.object({
  type: z.literal('error'),
  code: ErrorCode,
  message: z.string().max(2000),
  ref: z.string().max(128).optional(),
});
export type ErrorMessage = z.infer<typeof ErrorMessage>;

export const Pong = z.object({ type: z.literal('pong'), clientTimeMs: timeMs(), serverTimeMs: timeMs() });
export type Pong = z.infer<typeof Pong>;

export const Ack = z.object({ type: z.literal('ack'), ref: z.string().max(128), requestId: requestId() });
export type Ack = z.infer<typeof Ack>;

// ---------------------------------------------------------------- hub → camera

export const Pause = z.object({ type: z.literal('pause'), reason: z.string().max(500) });
export type Pause = z.infer<typeof Pause>;

export const Resume = z.object({ type: z.literal('resume'), reason: z.string().max(500) });
export type Resume = z.infer<typeof Resume>;

export const Settings = z.object({ type: z.literal('settings'), settings: CameraSettings });
export type Settings = z.infer<typeof Settings>;

export const SlotAssigned = z.object({ type: z.literal('slotAssigned'), slot: SlotId, worldFromCamera: Pose3.nullable().optional() });
export type SlotAssigned = z.infer<typeof SlotAssigned>;

// ---------------------------------------------------------------- hub → dashboard / robot

export const Poses = z.object({
  type: z.literal('poses'),
  /** Hub clock, ms since the epoch. */
  timeMs: timeMs(),
  targets: z.array(Pose).max(1000),
});
export type Poses = z.infer<typeof Poses>;

export const Cameras = z.object({
  type: z.literal('cameras'),
  timeMs: timeMs(),
  cameras: z.array(CameraInfo).max(4096),
  /** Recent camera joins the hub refused (slotTaken, noFreeSlot, unknownSlot), newest last, so the dashboard can say which phone to move. */
  rejected: z
    .array(
      z.object({
        deviceId: DeviceId,
        slot: SlotId.optional(),
        name: z.string().max(128).optional(),
        code: ErrorCode,
        message: z.string().max(2000),
        timeMs: timeMs(),
        heldBy: DeviceId.nullable().optional(),
      }),
    )
    .max(100)
    .optional(),
});
export type Cameras = z.infer<typeof Cameras>;

export const EventMessage = z.object({ type: z.literal('event'), event: HandoffEvent });
export type EventMessage = z.infer<typeof EventMessage>;

export const Config = z.object({
  type: z.literal('config'),
  grid: GridConfig,
  slots: z.array(SlotInfo).max(1024),
  worldFrame: WorldFrame,
  settings: HubSettings,
  recording: z.object({ active: z.boolean(), formats: z.array(z.enum(['csv', 'mcap'])), path: z.string().max(4096).optional() }),
  /** The read token robots and rosbridge clients need now (it changes with `rotateReadToken`). */
  readToken: z.string().max(256).optional(),
});
export type Config = z.infer<typeof Config>;

const RegistrationOverlap = z.object({
  a: SlotId,
  b: SlotId,
  pairs: z.number().int().min(0),
  inliers: z.number().int().min(0),
  /** RMS distance of the pair points from their centroid, m. */
  spreadM: z.number().min(0),
  residualRmsM: z.number().min(0).nullable(),
  yawStdDeg: z.number().min(0).nullable(),
  ready: z.boolean(),
  reason: z.string().max(500),
});

const RegistrationCamera = z.object({
  slot: SlotId,
  registered: z.boolean(),
  deltaYawDeg: z.number(),
  deltaM: Vec2,
  residualRmsM: z.number().min(0).nullable(),
  pairs: z.number().int().min(0),
  /** Proposed `world ← camera` pose. */
  worldFromCamera: Pose3,
});

/** Progress and result of automatic registration (dashboard). */
export const RegistrationMessage = z.object({
  type: z.literal('registration'),
  timeMs: timeMs(),
  state: z.enum(['collecting', 'accepted', 'cancelled']),
  originSlot: SlotId,
  ready: z.boolean(),
  outliers: z.number().int().min(0),
  overlaps: z.array(RegistrationOverlap).max(4096),
  cameras: z.array(RegistrationCamera).max(1024),
});
export type RegistrationMessage = z.infer<typeof RegistrationMessage>;

// ---------------------------------------------------------------- unions by direction

export const CameraToHub = z.discriminatedUnion('type', [Hello, Detections, Status, CalibrationMessage, DeviceReport, Ping]);
export type CameraToHub = z.infer<typeof CameraToHub>;

export const HubToCamera = z.discriminatedUnion('type', [Welcome, ErrorMessage, Pause, Resume, Settings, Pong, SlotAssigned, Ack]);
export type HubToCamera = z.infer<typeof HubToCamera>;

export const ConsumerToHub = z.discriminatedUnion('type', [
  Hello,
  Subscribe,
  Ping,
  SetGrid,
  MoveCamera,
  SetSettings,
  SetWorldFrame,
  Recording,
  StartRegistration,
  AcceptRegistration,
  CancelRegistration,
  RotateJoinToken,
  RotateReadToken,
]);
export type ConsumerToHub = z.infer<typeof ConsumerToHub>;

export const HubToConsumer = z.discriminatedUnion('type', [
  Welcome,
  ErrorMessage,
  Pong,
  Ack,
  Poses,
  Cameras,
  EventMessage,
  Config,
  RegistrationMessage,
]);
export type HubToConsumer = z.infer<typeof HubToConsumer>;

/** Everything a client may send, for the hub's first read before the role is known. */
export const ClientToHub = z.discriminatedUnion('type', [
  Hello,
  Ping,
  Detections,
  Status,
  CalibrationMessage,
  DeviceReport,
  Subscribe,
  SetGrid,
  MoveCamera,
  SetSettings,
  SetWorldFrame,
  Recording,
  StartRegistration,
  AcceptRegistration,
  CancelRegistration,
  RotateJoinToken,
  RotateReadToken,
]);
export type ClientToHub = z.infer<typeof ClientToHub>;

/** Consumer messages only the dashboard (admin token) may send; a robot sending one gets `forbidden`. */
export const ADMIN_MESSAGE_TYPES = [
  'setGrid',
  'moveCamera',
  'setSettings',
  'setWorldFrame',
  'recording',
  'startRegistration',
  'acceptRegistration',
  'cancelRegistration',
  'rotateJoinToken',
  'rotateReadToken',
] as const;
export type AdminMessageType = (typeof ADMIN_MESSAGE_TYPES)[number];
export function isAdminMessage(m: { type: string }): boolean {
  return (ADMIN_MESSAGE_TYPES as readonly string[]).includes(m.type);
}

/** Every message schema by `type`, in SPEC.md order. */
export const MESSAGE_SCHEMAS = {
  hello: Hello,
  ping: Ping,
  detections: Detections,
  status: Status,
  calibration: CalibrationMessage,
  deviceReport: DeviceReport,
  subscribe: Subscribe,
  setGrid: SetGrid,
  moveCamera: MoveCamera,
  setSettings: SetSettings,
  setWorldFrame: SetWorldFrame,
  recording: Recording,
  startRegistration: StartRegistration,
  acceptRegistration: AcceptRegistration,
  cancelRegistration: CancelRegistration,
  rotateJoinToken: RotateJoinToken,
  rotateReadToken: RotateReadToken,
  welcome: Welcome,
  error: ErrorMessage,
  pong: Pong,
  ack: Ack,
  pause: Pause,
  resume: Resume,
  settings: Settings,
  slotAssigned: SlotAssigned,
  poses: Poses,
  cameras: Cameras,
  event: EventMessage,
  config: Config,
  registration: RegistrationMessage,
} as const;
export type MessageType = keyof typeof MESSAGE_SCHEMAS;

/** Builds an `error` message. */
export function errorMessage(code: ErrorCode, message: string, ref?: string): ErrorMessage {
  return ref === undefined ? { type: 'error', code, message } : { type: 'error', code, message, ref };
}
