// The state one hub's handlers share: options, persisted state, the coordinator port, the session tables, the
// endpoints and the counters. Each handler is a top-level function taking this context.
import type { WebSocket } from 'ws';
import type { ErrorCode, HandoffEvent, Pose } from '@roundel/protocol';
import type { ClockDrift, DeviceReports, JoinRejections } from '../camera-health.ts';
import type { CoordinatorPort } from '../coord/port.ts';
import type { Recorder } from '../coord/index.ts';
import type { FoxgloveEndpoint } from '../foxglove/endpoint.ts';
import type { Logger } from '../log.ts';
import type { ResolvedHubOptions } from '../options.ts';
import type { PersistedState, Persistence } from '../persisted.ts';
import type { RosbridgeEndpoint } from '../rosbridge.ts';
import type { SlotTable } from '../slots.ts';
import type { JoinTokens } from '../tokens.ts';
import type { SessionTables } from './session.ts';

/** Counters for tests and the bench. */
export interface HubStats {
  connections: number;
  messagesIn: number;
  errorsSent: Partial<Record<ErrorCode, number>>;
  posesSent: number;
  droppedPoses: number;
  internalErrors: number;
  /** Poses withheld at the output because a number was not finite or not plausible (each logged as an error). */
  guardedPoses: number;
  /** Camera frames refused as physically implausible (badMessage). */
  implausibleFrames: number;
  /** Camera frames dropped unprocessed because their camera was over its time budget. */
  overBudgetFrames: number;
  /** Targets dropped from frames with more than detector.maxTargets. */
  trimmedTargets: number;
}

export function newStats(): HubStats {
  return {
    connections: 0,
    messagesIn: 0,
    errorsSent: {},
    posesSent: 0,
    droppedPoses: 0,
    internalErrors: 0,
    guardedPoses: 0,
    implausibleFrames: 0,
    overBudgetFrames: 0,
    trimmedTargets: 0,
  };
}

/** The recording the dashboard started (server/src/coord/recorder.ts writes it). */
export interface RecordingState {
  active: boolean;
  formats: ('csv' | 'mcap')[];
  path: string | undefined;
  recorder: Recorder | null;
  /** Hub time camera states last went into the recording. */
  stateMs: number;
}

/** What is waiting to be sent (server/src/hub/publisher.ts). */
export interface Outbox {
  /** Poses not sent yet, by target. */
  pendingPoses: Map<string, Pose>;
  pendingSincePerf: number;
  flushImmediate: NodeJS.Immediate | null;
  lastGuardLogMs: number;
  camerasDirty: boolean;
  camerasTimer: NodeJS.Timeout | null;
  configTimer: NodeJS.Timeout | null;
}

export interface HubContext {
  readonly o: ResolvedHubOptions;
  readonly log: Logger;
  readonly now: () => number;
  readonly startedMs: number;
  readonly state: PersistedState;
  readonly persist: Persistence;
  readonly coordinator: CoordinatorPort;
  readonly slots: SlotTable;
  readonly adminToken: string;
  /** The read token now (rotateReadToken replaces it). */
  readToken: string;
  readonly joinTokens: JoinTokens;
  readonly sessions: SessionTables;
  /** rosbridge and Foxglove sockets opened with the read token (closed when it is rotated). */
  readonly readTokenSockets: Set<WebSocket>;
  /** The latest hand-off events (MAX_EVENTS). */
  readonly events: HandoffEvent[];
  readonly stats: HubStats;
  /** Device reports, clock drift and refused joins, for the dashboard (server/src/camera-health.ts). */
  readonly deviceReports: DeviceReports;
  readonly clockDrift: ClockDrift;
  readonly rejections: JoinRejections;
  readonly recording: RecordingState;
  readonly outbox: Outbox;
  readonly rosbridge: RosbridgeEndpoint;
  readonly foxglove: FoxgloveEndpoint;
  /** The port the server is bound to (0 until it listens). */
  boundPort: number;
  /** hub.close() was called. */
  closed: boolean;
}

export function errorText(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}
