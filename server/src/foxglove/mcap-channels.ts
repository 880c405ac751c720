// The live Foxglove topics (channels.ts) in an MCAP recording: the same topics, schemas and encodings, so a recording
// and a live session open with the same layout, and ROS 2 tools decode the ros2msg/CDR channels.
import type { McapTypes } from '@mcap/core';
import type { CameraInfo, HandoffEvent, Pose } from '@roundel/protocol';
import {
  CAMERAS_TOPIC,
  EVENTS_TOPIC,
  POSES_TOPIC,
  SCENE_TOPIC,
  TARGETS_TOPIC,
  TF_TOPIC,
  fixedChannels,
  frameTransforms,
  jsonBytes,
  nsOf,
  poseInFrame,
  poseStampedCdr,
  posesInFrame,
  posesMessage,
  sceneUpdate,
  targetChannels,
  type ChannelSpec,
} from './channels.ts';

const enc = new TextEncoder();

/** What these channels need of an MCAP writer (@mcap/core's McapWriter, or the recorder's TimedMcapWriter). */
export interface McapSink {
  registerSchema(info: Omit<McapTypes.Schema, 'id'>): number | Promise<number>;
  registerChannel(info: Omit<McapTypes.Channel, 'id'>): number | Promise<number>;
  addMessage(m: McapTypes.Message): void | Promise<void>;
}

export class McapFoxgloveChannels {
  private readonly schemas = new Map<string, number>();
  private readonly fixed = new Map<string, number>();
  private readonly targets = new Map<string, [number, number]>();
  private readonly latest = new Map<string, Pose>();
  private seq = 0;
  /** Messages written, by topic. */
  readonly counts = new Map<string, number>();

  constructor(private readonly mcap: McapSink) {}

  private async channel(spec: ChannelSpec): Promise<number> {
    let schemaId = this.schemas.get(spec.schemaName);
    if (schemaId === undefined) {
      schemaId = await this.mcap.registerSchema({ name: spec.schemaName, encoding: spec.schemaEncoding, data: enc.encode(spec.schema) });
      this.schemas.set(spec.schemaName, schemaId);
    }
    return this.mcap.registerChannel({ schemaId, topic: spec.topic, messageEncoding: spec.encoding, metadata: new Map() });
  }

  /** Registers the fixed channels; call once after the writer's start. */
  async start(): Promise<void> {
    for (const spec of fixedChannels()) this.fixed.set(spec.topic, await this.channel(spec));
  }

  private async write(channelId: number, topic: string, logTimeMs: number, publishTimeMs: number, data: Uint8Array): Promise<void> {
    await this.mcap.addMessage({ channelId, sequence: this.seq++, logTime: nsOf(logTimeMs), publishTime: nsOf(publishTimeMs), data });
    this.counts.set(topic, (this.counts.get(topic) ?? 0) + 1);
  }

  /** One publish of the hub: roundel.Poses, per target PoseInFrame + PoseStamped (CDR), and all recent targets as PosesInFrame. */
  async writePoses(timeMs: number, poses: readonly Pose[]): Promise<void> {
    await this.write(this.fixed.get(POSES_TOPIC)!, POSES_TOPIC, timeMs, timeMs, jsonBytes(posesMessage(poses, timeMs)));
    for (const p of poses) {
      this.latest.set(p.targetId, p);
      let ids = this.targets.get(p.targetId);
      if (!ids) {
        const [a, b] = targetChannels(p.targetId);
        ids = [await this.channel(a), await this.channel(b)];
        this.targets.set(p.targetId, ids);
      }
      const t = p.timeMs ?? timeMs;
      const [a, b] = targetChannels(p.targetId);
      await this.write(ids[0], a.topic, timeMs, t, jsonBytes(poseInFrame(p, timeMs)));
      await this.write(ids[1], b.topic, timeMs, t, poseStampedCdr(p, timeMs));
    }
    const recent = [...this.latest.values()].filter((p) => timeMs - (p.timeMs ?? timeMs) < 1000);
    await this.write(this.fixed.get(TARGETS_TOPIC)!, TARGETS_TOPIC, timeMs, timeMs, jsonBytes(posesInFrame(recent, timeMs)));
  }

  /** Cameras, the scene and the transforms at one time. */
  async writeState(timeMs: number, cameras: readonly CameraInfo[]): Promise<void> {
    const recent = [...this.latest.values()].filter((p) => timeMs - (p.timeMs ?? timeMs) < 1000);
    await this.write(this.fixed.get(CAMERAS_TOPIC)!, CAMERAS_TOPIC, timeMs, timeMs, jsonBytes({ type: 'cameras', timeMs, cameras }));
    await this.write(this.fixed.get(SCENE_TOPIC)!, SCENE_TOPIC, timeMs, timeMs, jsonBytes(sceneUpdate(cameras, recent, timeMs)));
    await this.write(this.fixed.get(TF_TOPIC)!, TF_TOPIC, timeMs, timeMs, jsonBytes(frameTransforms(cameras, timeMs)));
  }

  async writeEvent(e: HandoffEvent): Promise<void> {
    await this.write(this.fixed.get(EVENTS_TOPIC)!, EVENTS_TOPIC, e.timeMs, e.timeMs, jsonBytes(e));
  }
}
