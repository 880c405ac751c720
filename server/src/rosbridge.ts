import type { WebSocket } from 'ws';
import {
  POSE_STAMPED_TYPE,
  POSE_STAMPED_TYPES,
  POSE_WITH_COVARIANCE_STAMPED_TYPES,
  ROS_WORLD_FRAME_ID,
  parsePoseTopic,
  parseRosbridge,
  poseTopic,
  rosTime,
  toPoseStamped,
  toPoseWithCovarianceStamped,
  type HubToRosbridge,
  type Pose,
  type RosStatusLevel,
} from '@roundel/protocol';
import { RateLimiter } from './limits.ts';
import { callRosapi, type RosTopic } from './rosapi.ts';

/** Topic with every target: geometry_msgs/PoseArray in the world frame, one pose per tracked target in targetId order. */
export const ALL_POSES_TOPIC = '/roundel/poses';
const POSE_ARRAY_TYPES = ['geometry_msgs/PoseArray', 'geometry_msgs/msg/PoseArray'];
/** Subscriptions one connection may hold (each its own id, type and throttle). */
const MAX_SUBSCRIPTIONS = 256;
/** Target topics remembered for rosapi/topics (the newest this many targets). */
const MAX_KNOWN_TARGETS = 1000;

type Kind = 'poseStamped' | 'poseWithCovariance' | 'poseArray';

interface Subscription {
  /** The subscription id the client gave ('' without one). */
  id: string;
  topic: string;
  targetId: string | null;
  kind: Kind;
  throttleMs: number;
  lastSentMs: number;
}

interface RosClient {
  ws: WebSocket;
  /** By topic, then by subscription id (as rosbridge keeps them). */
  subs: Map<string, Map<string, Subscription>>;
  count: number;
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
 * The rosbridge v2 endpoint (JSON): `subscribe`/`unsubscribe` (by subscription id) to `/roundel/<targetId>/pose`
 * (geometry_msgs/PoseStamped or PoseWithCovarianceStamped) and `/roundel/poses` (geometry_msgs/PoseArray), answered
 * with `publish`; `call_service` for the rosapi services (rosapi.ts). Every other op gets a `status` reply; the
 * connection stays.
 */
export class RosbridgeEndpoint {
  private clients = new Set<RosClient>();
  /** Target ids published so far, oldest first (for rosapi/topics). */
  private targets = new Set<string>();
  constructor(private readonly o: RosbridgeOptions) {}

  get size(): number {
    return this.clients.size;
  }

  accept(ws: WebSocket): void {
    const client: RosClient = { ws, subs: new Map(), count: 0, limiter: new RateLimiter(this.o.ratePerS, this.o.now()) };
    this.clients.add(client);
    ws.on('message', (data, isBinary) => this.onMessage(client, data as Buffer, isBinary));
    ws.on('close', () => this.clients.delete(client));
    ws.on('error', () => this.clients.delete(client));
  }

  /** The topics this endpoint publishes now: the all-poses topic, then one per target seen. */
  topics(): RosTopic[] {
    return [
      { topic: ALL_POSES_TOPIC, type: 'geometry_msgs/PoseArray' },
      ...[...this.targets].sort().map((t) => ({ topic: poseTopic(t), type: POSE_STAMPED_TYPE })),
    ];
  }

  private send(c: RosClient, m: HubToRosbridge): void {
    c.ws.send(JSON.stringify(m));
  }

  private status(c: RosClient, level: RosStatusLevel, msg: string, id?: string): void {
    this.send(c, id === undefined ? { op: 'status', level, msg } : { op: 'status', level, msg, id });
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
          if (m.type && !POSE_ARRAY_TYPES.includes(m.type))
            return this.status(c, 'error', `${m.topic} has type geometry_msgs/PoseArray, not ${m.type}`, m.id);
          kind = 'poseArray';
        } else if (targetId !== null) {
          if (!m.type || (POSE_STAMPED_TYPES as readonly string[]).includes(m.type)) kind = 'poseStamped';
          else if ((POSE_WITH_COVARIANCE_STAMPED_TYPES as readonly string[]).includes(m.type)) kind = 'poseWithCovariance';
          else
            return this.status(
              c,
              'error',
              `${m.topic} is geometry_msgs/PoseStamped or geometry_msgs/PoseWithCovarianceStamped, not ${m.type}`,
              m.id,
            );
        } else {
          return this.status(c, 'error', `unknown topic ${m.topic}; topics: /roundel/<targetId>/pose, ${ALL_POSES_TOPIC}`, m.id);
        }
        const id = m.id ?? '';
        let byId = c.subs.get(m.topic);
        if (!byId?.has(id) && c.count >= MAX_SUBSCRIPTIONS)
          return this.status(c, 'error', `tooManySubscriptions: at most ${MAX_SUBSCRIPTIONS} per connection; unsubscribe first`, m.id);
        if (!byId) c.subs.set(m.topic, (byId = new Map()));
        if (!byId.has(id)) c.count++;
        // Subscribing again with the same id replaces that subscription's type and throttle, as rosbridge does.
        byId.set(id, { id, topic: m.topic, targetId, kind, throttleMs: m.throttle_rate ?? 0, lastSentMs: -Infinity });
        return;
      }
      case 'unsubscribe': {
        const byId = c.subs.get(m.topic);
        if (!byId) return;
        // Without an id every subscription to the topic ends; with one, only that one.
        if (m.id === undefined) {
          c.count -= byId.size;
          c.subs.delete(m.topic);
        } else if (byId.delete(m.id)) {
          c.count--;
          if (byId.size === 0) c.subs.delete(m.topic);
        }
        return;
      }
      case 'call_service': {
        const reply = callRosapi(m.service, m.args, this.topics(), this.o.now());
        const base =
          m.id === undefined
            ? { op: 'service_response' as const, service: m.service }
            : { op: 'service_response' as const, service: m.service, id: m.id };
        if (reply === null)
          return this.send(c, {
            ...base,
            result: false,
            values: `service ${m.service} does not exist; this hub answers /rosapi/topics, /rosapi/topic_type, /rosapi/topics_for_type, /rosapi/get_time, /rosapi/services, /rosapi/nodes`,
          });
        return this.send(c, reply.ok ? { ...base, result: true, values: reply.values } : { ...base, result: false, values: reply.message });
      }
      case 'set_level':
        return;
      default:
        return this.status(
          c,
          'error',
          `op "${m.op}" is not supported: this endpoint publishes Roundel poses (subscribe/unsubscribe) and answers rosapi services (call_service)`,
          m.id,
        );
    }
  }

  /** Sends poses to every matching subscription; skips clients whose send buffer is full. */
  publish(poses: Pose[], timeMs: number): void {
    for (const p of poses) {
      if (this.targets.has(p.targetId)) continue;
      this.targets.add(p.targetId);
      if (this.targets.size > MAX_KNOWN_TARGETS) this.targets.delete(this.targets.values().next().value as string);
    }
    if (this.clients.size === 0 || poses.length === 0) return;
    const now = this.o.now();
    const byId = new Map(poses.map((p) => [p.targetId, p]));
    let arrayMsg: unknown = null;
    for (const c of this.clients) {
      if (c.count === 0) continue;
      if (c.ws.bufferedAmount > this.o.maxBufferedBytes) {
        this.o.onDroppedPose();
        continue;
      }
      for (const subs of c.subs.values()) {
        for (const sub of subs.values()) {
          if (sub.throttleMs > 0 && now - sub.lastSentMs < sub.throttleMs) continue;
          let msg: unknown;
          if (sub.kind === 'poseArray') {
            arrayMsg ??= {
              header: { stamp: rosTime(timeMs), frame_id: ROS_WORLD_FRAME_ID },
              poses: [...poses]
                .sort((a, b) => (a.targetId < b.targetId ? -1 : 1))
                .map((p) => toPoseStamped(p, ROS_WORLD_FRAME_ID, p.timeMs ?? timeMs).pose),
            };
            msg = arrayMsg;
          } else {
            const p = byId.get(sub.targetId as string);
            if (!p) continue;
            const stamp = p.timeMs ?? timeMs;
            msg =
              sub.kind === 'poseStamped'
                ? toPoseStamped(p, ROS_WORLD_FRAME_ID, stamp)
                : toPoseWithCovarianceStamped(p, ROS_WORLD_FRAME_ID, stamp);
          }
          sub.lastSentMs = now;
          // rosbridge's publish carries no subscription id: a client with two subscriptions on a topic gets each.
          c.ws.send(JSON.stringify({ op: 'publish', topic: sub.topic, msg }));
        }
      }
    }
  }

  closeAll(): void {
    for (const c of this.clients) c.ws.terminate();
    this.clients.clear();
  }
}
