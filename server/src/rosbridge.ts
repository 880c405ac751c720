import type { WebSocket } from 'ws';
import {
  POSE_STAMPED_TYPES, POSE_WITH_COVARIANCE_STAMPED_TYPES, ROS_WORLD_FRAME_ID, parsePoseTopic, parseRosbridge, rosTime,
  toPoseStamped, toPoseWithCovarianceStamped,
  type HubToRosbridge, type Pose, type RosStatusLevel,
} from '@roundel/protocol';
import { RateLimiter } from './limits.ts';

/** Topic with every target: geometry_msgs/PoseArray in the world frame, one pose per tracked target in targetId order. */
export const ALL_POSES_TOPIC = '/roundel/poses';
const POSE_ARRAY_TYPES = ['geometry_msgs/PoseArray', 'geometry_msgs/msg/PoseArray'];

type Kind = 'poseStamped' | 'poseWithCovariance' | 'poseArray';

interface Subscription {
  topic: string;
  targetId: string | null;
  kind: Kind;
  throttleMs: number;
  lastSentMs: number;
  ids: Set<string>;
}

interface RosClient {
  ws: WebSocket;
  subs: Map<string, Subscription>;
  limiter: RateLimiter;
}

export interface RosbridgeOptions {
  maxMessageBytes: number;
  ratePerS: number;
  maxBufferedBytes: number;
  now: () => number;
  onDroppedPose(): void;
}

/**
 * The rosbridge v2 endpoint (JSON): `subscribe`/`unsubscribe` to `/roundel/<targetId>/pose`
 * (geometry_msgs/PoseStamped or PoseWithCovarianceStamped) and `/roundel/poses` (geometry_msgs/PoseArray),
 * answered with `publish`. Every other op gets a `status` reply; the connection stays.
 */
export class RosbridgeEndpoint {
  private clients = new Set<RosClient>();
  constructor(private readonly o: RosbridgeOptions) {}

  get size(): number {
    return this.clients.size;
  }

  accept(ws: WebSocket): void {
    const client: RosClient = { ws, subs: new Map(), limiter: new RateLimiter(this.o.ratePerS, this.o.now()) };
    this.clients.add(client);
    ws.on('message', (data, isBinary) => this.onMessage(client, data as Buffer, isBinary));
    ws.on('close', () => this.clients.delete(client));
    ws.on('error', () => this.clients.delete(client));
  }

  private status(c: RosClient, level: RosStatusLevel, msg: string, id?: string): void {
    const m: HubToRosbridge = id === undefined ? { op: 'status', level, msg } : { op: 'status', level, msg, id };
    c.ws.send(JSON.stringify(m));
  }

  private onMessage(c: RosClient, data: Buffer, isBinary: boolean): void {
    const verdict = c.limiter.check(this.o.now());
    if (verdict === 'close') return void c.ws.close(1008, 'rateLimited');
    if (verdict !== 'pass') {
      if (verdict === 'reply') this.status(c, 'error', 'rateLimited: too many messages per second; dropped');
      return;
    }
    const parsed = parseRosbridge(isBinary ? data : data.toString('utf8'), { maxBytes: this.o.maxMessageBytes });
    if (!parsed.ok) return this.status(c, 'error', `${parsed.code}: ${parsed.message}`);
    const m = parsed.message;
    switch (m.op) {
      case 'subscribe': {
        const targetId = parsePoseTopic(m.topic);
        let kind: Kind;
        if (m.topic === ALL_POSES_TOPIC) {
          if (m.type && !POSE_ARRAY_TYPES.includes(m.type)) return this.status(c, 'error', `${m.topic} has type geometry_msgs/PoseArray, not ${m.type}`, m.id);
          kind = 'poseArray';
        } else if (targetId !== null) {
          if (!m.type || (POSE_STAMPED_TYPES as readonly string[]).includes(m.type)) kind = 'poseStamped';
          else if ((POSE_WITH_COVARIANCE_STAMPED_TYPES as readonly string[]).includes(m.type)) kind = 'poseWithCovariance';
          else return this.status(c, 'error', `${m.topic} is geometry_msgs/PoseStamped or geometry_msgs/PoseWithCovarianceStamped, not ${m.type}`, m.id);
        } else {
          return this.status(c, 'error', `unknown topic ${m.topic}; topics: /roundel/<targetId>/pose, ${ALL_POSES_TOPIC}`, m.id);
        }
        const sub = c.subs.get(m.topic) ?? { topic: m.topic, targetId, kind, throttleMs: 0, lastSentMs: -Infinity, ids: new Set<string>() };
        sub.kind = kind;
        sub.throttleMs = m.throttle_rate ?? 0;
        sub.ids.add(m.id ?? '');
        c.subs.set(m.topic, sub);
        return;
      }
      case 'unsubscribe': {
        const sub = c.subs.get(m.topic);
        if (!sub) return;
        sub.ids.delete(m.id ?? '');
        if (m.id === undefined || sub.ids.size === 0) c.subs.delete(m.topic);
        return;
      }
      case 'set_level':
        return;
      default:
        return this.status(c, 'error', `op "${m.op}" is not supported: this endpoint only publishes Roundel poses (subscribe/unsubscribe)`, m.id);
    }
  }

  /** Sends poses to every matching subscription; skips clients whose send buffer is full. */
  publish(poses: Pose[], timeMs: number): void {
    if (this.clients.size === 0 || poses.length === 0) return;
    const now = this.o.now();
    const byId = new Map(poses.map((p) => [p.targetId, p]));
    for (const c of this.clients) {
      if (c.subs.size === 0) continue;
      if (c.ws.bufferedAmount > this.o.maxBufferedBytes) {
        this.o.onDroppedPose();
        continue;
      }
      for (const sub of c.subs.values()) {
        if (sub.throttleMs > 0 && now - sub.lastSentMs < sub.throttleMs) continue;
        let msg: unknown;
        if (sub.kind === 'poseArray') {
          const sorted = [...poses].sort((a, b) => (a.targetId < b.targetId ? -1 : 1));
          msg = {
            header: { stamp: rosTime(timeMs), frame_id: ROS_WORLD_FRAME_ID },
            poses: sorted.map((p) => toPoseStamped(p, ROS_WORLD_FRAME_ID, p.timeMs ?? timeMs).pose),
          };
        } else {
          const p = byId.get(sub.targetId as string);
          if (!p) continue;
          const stamp = p.timeMs ?? timeMs;
          msg = sub.kind === 'poseStamped' ? toPoseStamped(p, ROS_WORLD_FRAME_ID, stamp) : toPoseWithCovarianceStamped(p, ROS_WORLD_FRAME_ID, stamp);
        }
        sub.lastSentMs = now;
        c.ws.send(JSON.stringify({ op: 'publish', topic: sub.topic, msg }));
      }
    }
  }

  closeAll(): void {
    for (const c of this.clients) c.ws.terminate();
    this.clients.clear();
  }
}
