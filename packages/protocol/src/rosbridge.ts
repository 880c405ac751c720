import { z } from 'zod';
import { DEFAULT_MAX_MESSAGE_BYTES, decodeJson, formatIssue, type ParseFailure } from './parse.ts';
import type { Pose } from './values.ts';

// The subset of the rosbridge v2 protocol the hub speaks, so stock roslib / roslibpy clients can subscribe to
// `/roundel/<targetId>/pose` (geometry_msgs/PoseStamped, REP 103 world frame). Field names are rosbridge's (snake_case).

const id = () => z.string().max(256).optional();
const topic = () => z.string().min(1).max(256);
const msgType = () => z.string().max(256);

export const RosSubscribe = z.object({
  op: z.literal('subscribe'),
  id: id(),
  topic: topic(),
  type: msgType().optional(),
  throttle_rate: z.number().int().min(0).optional(),
  queue_length: z.number().int().min(0).optional(),
  fragment_size: z.number().int().min(1).optional(),
  compression: z.string().max(32).optional(),
});
export type RosSubscribe = z.infer<typeof RosSubscribe>;

export const RosUnsubscribe = z.object({ op: z.literal('unsubscribe'), id: id(), topic: topic() });
export type RosUnsubscribe = z.infer<typeof RosUnsubscribe>;

export const RosAdvertise = z.object({ op: z.literal('advertise'), id: id(), topic: topic(), type: msgType() });
export type RosAdvertise = z.infer<typeof RosAdvertise>;

export const RosUnadvertise = z.object({ op: z.literal('unadvertise'), id: id(), topic: topic() });
export type RosUnadvertise = z.infer<typeof RosUnadvertise>;

export const RosPublish = z.object({
  op: z.literal('publish'),
  id: id(),
  topic: topic(),
  msg: z.record(z.string(), z.unknown()),
  latch: z.boolean().optional(),
});
export type RosPublish = z.infer<typeof RosPublish>;

export const RosCallService = z.object({
  op: z.literal('call_service'),
  id: id(),
  service: z.string().min(1).max(256),
  type: msgType().optional(),
  args: z.union([z.record(z.string(), z.unknown()), z.array(z.unknown())]).optional(),
  fragment_size: z.number().int().min(1).optional(),
  compression: z.string().max(32).optional(),
});
export type RosCallService = z.infer<typeof RosCallService>;

export const RosServiceResponse = z.object({
  op: z.literal('service_response'),
  id: id(),
  service: z.string().min(1).max(256),
  values: z.unknown().optional(),
  result: z.boolean(),
});
export type RosServiceResponse = z.infer<typeof RosServiceResponse>;

export const RosStatusLevel = z.enum(['info', 'warning', 'error', 'none']);
export type RosStatusLevel = z.infer<typeof RosStatusLevel>;

export const RosSetLevel = z.object({ op: z.literal('set_level'), id: id(), level: RosStatusLevel });
export type RosSetLevel = z.infer<typeof RosSetLevel>;

export const RosStatus = z.object({ op: z.literal('status'), id: id(), level: RosStatusLevel, msg: z.string().max(2000) });
export type RosStatus = z.infer<typeof RosStatus>;

/** What a rosbridge client may send to the hub. */
export const RosbridgeToHub = z.discriminatedUnion('op', [
  RosSubscribe,
  RosUnsubscribe,
  RosAdvertise,
  RosUnadvertise,
  RosPublish,
  RosCallService,
  RosSetLevel,
]);
export type RosbridgeToHub = z.infer<typeof RosbridgeToHub>;

/** What the hub sends to a rosbridge client. */
export const HubToRosbridge = z.discriminatedUnion('op', [RosPublish, RosServiceResponse, RosStatus]);
export type HubToRosbridge = z.infer<typeof HubToRosbridge>;

const OPS_TO_HUB = new Set<string>(RosbridgeToHub.options.map((o) => o.shape.op.value));

/** Like parseMessage, for rosbridge frames from a client (discriminated by `op`). Never throws. */
export function parseRosbridge(
  raw: string | ArrayBuffer | Uint8Array,
  options: { maxBytes?: number } = {},
): { ok: true; message: RosbridgeToHub } | ParseFailure {
  const json = decodeJson(raw, options.maxBytes ?? DEFAULT_MAX_MESSAGE_BYTES);
  if (!json.ok) return json;
  const value = json.value;
  if (typeof value !== 'object' || value === null || Array.isArray(value)) {
    return { ok: false, code: 'badMessage', message: 'expected a JSON object with a string "op"' };
  }
  const op = (value as { op?: unknown }).op;
  if (typeof op !== 'string') return { ok: false, code: 'badMessage', message: 'op: expected string' };
  const ref = op.slice(0, 64);
  if (!OPS_TO_HUB.has(op)) return { ok: false, code: 'unknownType', message: `unsupported rosbridge op "${ref}"`, ref };
  const result = RosbridgeToHub.safeParse(value);
  if (!result.success) return { ok: false, code: 'badMessage', message: formatIssue(result.error.issues), ref };
  return { ok: true, message: result.data };
}

/** ROS message type names the pose topics answer to (ROS 1 and ROS 2 spellings). */
export const POSE_STAMPED_TYPE = 'geometry_msgs/PoseStamped';
export const POSE_STAMPED_TYPES = ['geometry_msgs/PoseStamped', 'geometry_msgs/msg/PoseStamped'] as const;
export const POSE_WITH_COVARIANCE_STAMPED_TYPES = [
  'geometry_msgs/PoseWithCovarianceStamped',
  'geometry_msgs/msg/PoseWithCovarianceStamped',
] as const;

/** Default ROS frame id of the Roundel world frame. */
export const ROS_WORLD_FRAME_ID = 'world';

/** `/roundel/<targetId>/pose`. */
export function poseTopic(targetId: string): string {
  return `/roundel/${targetId}/pose`;
}

/** `/roundel/t0/pose` → 't0'; null for any other topic. */
export function parsePoseTopic(topicName: string): string | null {
  const m = /^\/roundel\/([A-Za-z0-9_]{1,64})\/pose$/.exec(topicName);
  return m ? m[1] : null;
}

/** ROS time; both spellings: ROS 2 `sec`/`nanosec`, ROS 1 `secs`/`nsecs`. */
export interface RosTime {
  sec: number;
  nanosec: number;
  secs: number;
  nsecs: number;
}

export interface PoseStampedMsg {
  header: { stamp: RosTime; frame_id: string };
  pose: { position: { x: number; y: number; z: number }; orientation: { x: number; y: number; z: number; w: number } };
}

export interface PoseWithCovarianceStampedMsg {
  header: { stamp: RosTime; frame_id: string };
  pose: { pose: PoseStampedMsg['pose']; covariance: number[] };
}

/** Milliseconds since the epoch → ROS time. */
export function rosTime(stampMs: number): RosTime {
  if (!Number.isFinite(stampMs) || stampMs < 0) throw new RangeError(`rosTime: stampMs must be a finite number >= 0, got ${stampMs}`);
  const sec = Math.floor(stampMs / 1000);
  const nanosec = Math.min(999_999_999, Math.round((stampMs - sec * 1000) * 1e6));
  return { sec, nanosec, secs: sec, nsecs: nanosec };
}

function rosPose(pose: Pose): PoseStampedMsg['pose'] {
  const yaw = pose.yaw ?? 0;
  const [x, y, z] = pose.position;
  // Rotation about world z (REP 103: x forward/east, y left/north, z up); identity without a yaw.
  return { position: { x, y, z }, orientation: { x: 0, y: 0, z: Math.sin(yaw / 2), w: Math.cos(yaw / 2) } };
}

/** A Roundel pose as geometry_msgs/PoseStamped in the world frame (REP 103), stamped with `stampMs` (default pose.timeMs). */
export function toPoseStamped(pose: Pose, frameId: string = ROS_WORLD_FRAME_ID, stampMs?: number): PoseStampedMsg {
  const t = stampMs ?? pose.timeMs;
  if (t === undefined) throw new RangeError('toPoseStamped: stampMs is required when pose.timeMs is absent');
  return { header: { stamp: rosTime(t), frame_id: frameId }, pose: rosPose(pose) };
}

/**
 * geometry_msgs/PoseWithCovarianceStamped: the 6×6 row-major covariance (x, y, z, rotX, rotY, rotZ) holds the
 * position covariance; rotation variances are 1e6 (unknown) unless a yaw is given (then rotZ gets `yawVariance`).
 */
export function toPoseWithCovarianceStamped(
  pose: Pose,
  frameId: string = ROS_WORLD_FRAME_ID,
  stampMs?: number,
  yawVariance = 1e6,
): PoseWithCovarianceStampedMsg {
  const stamped = toPoseStamped(pose, frameId, stampMs);
  const cov = new Array<number>(36).fill(0);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) cov[r * 6 + c] = pose.covariance[r * 3 + c];
  cov[21] = 1e6;
  cov[28] = 1e6;
  cov[35] = pose.yaw === undefined ? 1e6 : yawVariance;
  return { header: stamped.header, pose: { pose: stamped.pose, covariance: cov } };
}
