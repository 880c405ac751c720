// The Foxglove topics the hub serves live (/foxglove) and records (MCAP): names, schemas and message builders.
import { PoseInFrame, PosesInFrame, SceneUpdate, FrameTransforms } from '@foxglove/schemas/jsonschema.js';
import { floorFootprint, defaultCameraModel, quaternionFromMatrix } from '@roundel/geometry';
import {
  ROS_WORLD_FRAME_ID,
  ROUNDEL_JSON_SCHEMA_NAMES,
  roundelJsonSchemas,
  toPoseStamped,
  type CameraInfo,
  type HandoffEvent,
  type Pose,
  type Poses,
} from '@roundel/protocol';
import { POSE_STAMPED_ROS2, POSE_STAMPED_ROS2MSG, encodePoseStamped } from './ros2.ts';

export interface ChannelSpec {
  topic: string;
  encoding: 'json' | 'cdr';
  schemaName: string;
  schema: string;
  schemaEncoding: 'jsonschema' | 'ros2msg';
}

const json = (topic: string, schemaName: string, schema: unknown): ChannelSpec => ({
  topic,
  encoding: 'json',
  schemaName,
  schema: JSON.stringify(schema),
  schemaEncoding: 'jsonschema',
});

/** Per target: foxglove.PoseInFrame (JSON). */
export const targetPoseTopic = (targetId: string) => `/roundel/${targetId}/pose`;
/** Per target: geometry_msgs/msg/PoseStamped (ros2msg, CDR), for ROS 2 tools. */
export const targetPoseStampedTopic = (targetId: string) => `/roundel/${targetId}/pose_stamped`;
/** Every target: foxglove.PosesInFrame. */
export const TARGETS_TOPIC = '/roundel/targets';
/** Every pose as the hub publishes it (roundel.Poses, the protocol's `poses` message). */
export const POSES_TOPIC = '/roundel/poses';
/** Camera footprints, camera bodies and target markers: foxglove.SceneUpdate. */
export const SCENE_TOPIC = '/roundel/scene';
/** world → camera_<slot>: foxglove.FrameTransforms. */
export const TF_TOPIC = '/tf';
/** Camera states (roundel.Cameras, the protocol's `cameras` message). */
export const CAMERAS_TOPIC = '/roundel/cameras';
/** Hand-off events (roundel.HandoffEvent). */
export const EVENTS_TOPIC = '/roundel/events';

/** The channels every session has, in a fixed order. */
export function fixedChannels(): ChannelSpec[] {
  const s = roundelJsonSchemas();
  return [
    json(TARGETS_TOPIC, 'foxglove.PosesInFrame', PosesInFrame),
    json(POSES_TOPIC, ROUNDEL_JSON_SCHEMA_NAMES.poses, s.poses),
    json(SCENE_TOPIC, 'foxglove.SceneUpdate', SceneUpdate),
    json(TF_TOPIC, 'foxglove.FrameTransforms', FrameTransforms),
    json(CAMERAS_TOPIC, ROUNDEL_JSON_SCHEMA_NAMES.cameras, s.cameras),
    json(EVENTS_TOPIC, ROUNDEL_JSON_SCHEMA_NAMES.event, s.event),
  ];
}

/** The two channels of one target. */
export function targetChannels(targetId: string): [ChannelSpec, ChannelSpec] {
  return [
    json(targetPoseTopic(targetId), 'foxglove.PoseInFrame', PoseInFrame),
    {
      topic: targetPoseStampedTopic(targetId),
      encoding: 'cdr',
      schemaName: POSE_STAMPED_ROS2,
      schema: POSE_STAMPED_ROS2MSG,
      schemaEncoding: 'ros2msg',
    },
  ];
}

const enc = new TextEncoder();
export const jsonBytes = (v: unknown) => enc.encode(JSON.stringify(v));

/** ms since the epoch → Foxglove time {sec, nsec}. */
export function fxTime(ms: number): { sec: number; nsec: number } {
  const sec = Math.floor(ms / 1000);
  return { sec, nsec: Math.min(999_999_999, Math.round((ms - sec * 1000) * 1e6)) };
}
/** ms since the epoch → ns, for message log times. */
export const nsOf = (ms: number) => BigInt(Math.round(ms * 1e6));

const poseOf = (p: Pose) => toPoseStamped(p, ROS_WORLD_FRAME_ID, p.timeMs ?? 0).pose;

export function poseInFrame(p: Pose, timeMs: number) {
  return { timestamp: fxTime(p.timeMs ?? timeMs), frame_id: ROS_WORLD_FRAME_ID, pose: poseOf(p) };
}

export function poseStampedCdr(p: Pose, timeMs: number): Uint8Array {
  return encodePoseStamped(toPoseStamped(p, ROS_WORLD_FRAME_ID, p.timeMs ?? timeMs));
}

export function posesInFrame(poses: readonly Pose[], timeMs: number) {
  const sorted = [...poses].sort((a, b) => (a.targetId < b.targetId ? -1 : 1));
  return { timestamp: fxTime(timeMs), frame_id: ROS_WORLD_FRAME_ID, poses: sorted.map(poseOf) };
}

export function posesMessage(poses: readonly Pose[], timeMs: number): Poses {
  return { type: 'poses', timeMs, targets: [...poses] };
}

export const cameraFrameId = (c: Pick<CameraInfo, 'slot' | 'deviceId'>) =>
  `camera_${(c.slot ?? c.deviceId).replace(/[^A-Za-z0-9_]/g, '_')}`;

/** world → camera_<slot> for every placed camera (camera frame as OpenCV's: x right, y down, z forward). */
export function frameTransforms(cameras: readonly CameraInfo[], timeMs: number) {
  return {
    transforms: cameras
      .filter((c) => c.worldFromCamera)
      .map((c) => {
        const { R, t } = c.worldFromCamera!;
        const [w, x, y, z] = quaternionFromMatrix(R);
        return {
          timestamp: fxTime(timeMs),
          parent_frame_id: ROS_WORLD_FRAME_ID,
          child_frame_id: cameraFrameId(c),
          translation: { x: t[0], y: t[1], z: t[2] },
          rotation: { x, y, z, w },
        };
      }),
  };
}

const STATE_COLOURS: Record<string, { r: number; g: number; b: number; a: number }> = {
  active: { r: 0.2, g: 0.8, b: 0.3, a: 1 },
  searching: { r: 0.95, g: 0.7, b: 0.1, a: 1 },
  paused: { r: 0.5, g: 0.5, b: 0.55, a: 1 },
};
const colour = (state: string) => STATE_COLOURS[state] ?? { r: 0.85, g: 0.25, b: 0.2, a: 1 };
const ZERO = { sec: 0, nsec: 0 };
const IDENTITY = { x: 0, y: 0, z: 0, w: 1 };

function entity(
  id: string,
  timeMs: number,
  lifetimeMs: number,
  parts: Partial<Record<'arrows' | 'cubes' | 'spheres' | 'lines' | 'texts', unknown[]>>,
) {
  return {
    timestamp: fxTime(timeMs),
    frame_id: ROS_WORLD_FRAME_ID,
    id,
    lifetime: lifetimeMs ? fxTime(lifetimeMs) : ZERO,
    frame_locked: false,
    metadata: [],
    arrows: parts.arrows ?? [],
    cubes: parts.cubes ?? [],
    spheres: parts.spheres ?? [],
    cylinders: [],
    lines: parts.lines ?? [],
    triangles: [],
    texts: parts.texts ?? [],
    models: [],
  };
}

/**
 * foxglove.SceneUpdate: per placed camera its floor footprint (line loop at z = 0, through its calibration or the
 * default lens), a small box at its position and its name; per target a sphere and its id (1 s lifetime).
 */
export function sceneUpdate(cameras: readonly CameraInfo[], poses: readonly Pose[], timeMs: number) {
  const entities: unknown[] = [];
  for (const c of cameras) {
    if (!c.worldFromCamera) continue;
    const res =
      c.resolution ?? (c.calibration ? { width: c.calibration.width, height: c.calibration.height } : { width: 1280, height: 720 });
    const model =
      c.calibration && c.calibration.width === res.width && c.calibration.height === res.height
        ? c.calibration
        : defaultCameraModel(res.width, res.height);
    // A lens model with no preimage for some border pixels gives NaN there: those points are left out, never sent.
    const poly = floorFootprint(model, c.worldFromCamera, 8).filter(([px, py]) => Number.isFinite(px) && Number.isFinite(py));
    const t = c.worldFromCamera.t;
    const [w, x, y, z] = quaternionFromMatrix(c.worldFromCamera.R);
    const col = colour(c.connected ? c.state : 'offline');
    entities.push(
      entity(cameraFrameId(c), timeMs, 0, {
        lines: [
          {
            type: 1,
            pose: { position: { x: 0, y: 0, z: 0 }, orientation: IDENTITY },
            thickness: 0.02,
            scale_invariant: false,
            points: poly.map(([px, py]) => ({ x: px, y: py, z: 0 })),
            color: col,
            colors: [],
            indices: [],
          },
        ],
        cubes: [
          {
            pose: { position: { x: t[0], y: t[1], z: t[2] }, orientation: { x, y, z, w } },
            size: { x: 0.08, y: 0.16, z: 0.02 },
            color: col,
          },
        ],
        texts: [
          {
            pose: { position: { x: t[0], y: t[1], z: t[2] + 0.15 }, orientation: IDENTITY },
            billboard: true,
            font_size: 14,
            scale_invariant: true,
            color: col,
            text: `${c.slot ?? c.deviceId} ${c.connected ? c.state : 'offline'}`,
          },
        ],
      }),
    );
  }
  for (const p of poses) {
    const [px, py, pz] = p.position;
    entities.push(
      entity(`target_${p.targetId}`, p.timeMs ?? timeMs, 1000, {
        spheres: [
          {
            pose: { position: { x: px, y: py, z: pz }, orientation: IDENTITY },
            size: { x: 0.12, y: 0.12, z: 0.02 },
            color: { r: 0.1, g: 0.45, b: 0.95, a: 0.9 },
          },
        ],
        texts: [
          {
            pose: { position: { x: px, y: py, z: pz + 0.12 }, orientation: IDENTITY },
            billboard: true,
            font_size: 14,
            scale_invariant: true,
            color: { r: 1, g: 1, b: 1, a: 1 },
            text: p.targetId,
          },
        ],
      }),
    );
  }
  return { deletions: [], entities };
}

export type { HandoffEvent };
