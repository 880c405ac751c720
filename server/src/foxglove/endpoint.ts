// The Foxglove WebSocket endpoint (foxglove.websocket.v1, @foxglove/ws-protocol's FoxgloveServer) on the hub's port
// at /foxglove: poses at the rate the hub publishes them, cameras / scene / transforms twice a second, events as they
// happen, and the hub's clock (the `time` capability) ten times a second. Only subscribed channels are encoded.
import { createRequire } from 'node:module';
import type { IncomingMessage } from 'node:http';
import type { WebSocket } from 'ws';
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
} from './channels.ts';

// A CommonJS package whose named exports Node's ESM loader cannot see (under tsx `import { FoxgloveServer }` fails).
const { FoxgloveServer } = createRequire(import.meta.url)('@foxglove/ws-protocol') as typeof import('@foxglove/ws-protocol');
type FoxgloveServer = InstanceType<typeof FoxgloveServer>;

/** Targets that get their own channels (the newest; older ones are removed). */
const MAX_TARGET_CHANNELS = 500;
/** How often cameras, scene and transforms are sent, ms. */
const STATE_PERIOD_MS = 500;
/** How often the hub's clock is sent, ms. */
const TIME_PERIOD_MS = 100;

export interface FoxgloveOptions {
  /** Hub clock, ms since the epoch. */
  now: () => number;
  /** The cameras as the dashboard sees them (state, calibration, world pose). */
  cameras: () => CameraInfo[];
  maxBufferedBytes: number;
  onDroppedPose(): void;
}

export class FoxgloveEndpoint {
  readonly server = new FoxgloveServer({ name: 'Roundel hub', capabilities: ['time'], supportedEncodings: ['json', 'cdr'] });
  private readonly fixed = new Map<string, number>();
  private readonly targets = new Map<string, [number, number]>();
  private readonly subscribed = new Set<number>();
  private readonly sockets = new Set<WebSocket>();
  private latest = new Map<string, Pose>();
  private stateTimer: NodeJS.Timeout | null = null;
  private timeTimer: NodeJS.Timeout | null = null;

  constructor(private readonly o: FoxgloveOptions) {
    for (const spec of fixedChannels()) this.fixed.set(spec.topic, this.server.addChannel(spec));
    this.server.on('subscribe', (id) => {
      this.subscribed.add(id);
      // A new subscriber to a state channel gets the current state now, not in up to STATE_PERIOD_MS.
      if (id === this.fixed.get(CAMERAS_TOPIC) || id === this.fixed.get(SCENE_TOPIC) || id === this.fixed.get(TF_TOPIC))
        setImmediate(() => this.sendState());
    });
    this.server.on('unsubscribe', (id) => this.subscribed.delete(id));
    this.server.on('error', () => undefined);
  }

  /** `handleProtocols` for the WebSocketServer: accepts only foxglove.websocket.v1. */
  handleProtocols = (protocols: Set<string>, _req: IncomingMessage): string | false => this.server.handleProtocols(protocols);

  get size(): number {
    return this.sockets.size;
  }

  accept(ws: WebSocket, name: string): void {
    this.sockets.add(ws);
    ws.on('close', () => {
      this.sockets.delete(ws);
      if (this.sockets.size === 0) this.stopTimers();
    });
    this.server.handleConnection(ws as unknown as Parameters<FoxgloveServer['handleConnection']>[0], name);
    this.startTimers();
  }

  private startTimers(): void {
    this.stateTimer ??= setInterval(() => this.sendState(), STATE_PERIOD_MS);
    this.stateTimer.unref();
    this.timeTimer ??= setInterval(() => this.server.broadcastTime(nsOf(this.o.now())), TIME_PERIOD_MS);
    this.timeTimer.unref();
  }

  private stopTimers(): void {
    if (this.stateTimer) clearInterval(this.stateTimer);
    if (this.timeTimer) clearInterval(this.timeTimer);
    this.stateTimer = this.timeTimer = null;
  }

  private send(id: number | undefined, timeMs: number, payload: () => Uint8Array): void {
    if (id === undefined || !this.subscribed.has(id)) return;
    this.server.sendMessage(id, nsOf(timeMs), payload() as Uint8Array<ArrayBuffer>);
  }

  private congested(): boolean {
    for (const ws of this.sockets) if (ws.bufferedAmount > this.o.maxBufferedBytes) return true;
    return false;
  }

  /** Poses as the hub publishes them: per-target PoseInFrame and PoseStamped (CDR), all targets, the roundel.Poses message. */
  publishPoses(poses: readonly Pose[], timeMs: number): void {
    for (const p of poses) {
      this.latest.set(p.targetId, p);
      if (!this.targets.has(p.targetId)) {
        const [a, b] = targetChannels(p.targetId);
        this.targets.set(p.targetId, [this.server.addChannel(a), this.server.addChannel(b)]);
        if (this.targets.size > MAX_TARGET_CHANNELS) {
          const [oldest, ids] = this.targets.entries().next().value as [string, [number, number]];
          for (const id of ids) this.server.removeChannel(id);
          this.targets.delete(oldest);
          this.latest.delete(oldest);
        }
      }
    }
    if (this.sockets.size === 0 || this.subscribed.size === 0) return;
    if (this.congested()) return this.o.onDroppedPose();
    for (const p of poses) {
      const [jsonId, cdrId] = this.targets.get(p.targetId)!;
      const t = p.timeMs ?? timeMs;
      this.send(jsonId, t, () => jsonBytes(poseInFrame(p, timeMs)));
      this.send(cdrId, t, () => poseStampedCdr(p, timeMs));
    }
    this.send(this.fixed.get(TARGETS_TOPIC), timeMs, () =>
      jsonBytes(
        posesInFrame(
          [...this.latest.values()].filter((p) => timeMs - (p.timeMs ?? timeMs) < 1000),
          timeMs,
        ),
      ),
    );
    this.send(this.fixed.get(POSES_TOPIC), timeMs, () => jsonBytes(posesMessage(poses, timeMs)));
  }

  publishEvent(e: HandoffEvent): void {
    if (this.sockets.size) this.send(this.fixed.get(EVENTS_TOPIC), e.timeMs, () => jsonBytes(e));
  }

  private sendState(): void {
    if (this.sockets.size === 0) return;
    const ids = [CAMERAS_TOPIC, SCENE_TOPIC, TF_TOPIC].map((t) => this.fixed.get(t)!);
    if (!ids.some((id) => this.subscribed.has(id))) return;
    const timeMs = this.o.now();
    const cameras = this.o.cameras();
    this.send(ids[0], timeMs, () => jsonBytes({ type: 'cameras', timeMs, cameras }));
    const recent = [...this.latest.values()].filter((p) => timeMs - (p.timeMs ?? timeMs) < 1000);
    this.send(ids[1], timeMs, () => jsonBytes(sceneUpdate(cameras, recent, timeMs)));
    this.send(ids[2], timeMs, () => jsonBytes(frameTransforms(cameras, timeMs)));
  }

  closeAll(): void {
    this.stopTimers();
    for (const ws of this.sockets) ws.terminate();
    this.sockets.clear();
  }
}
