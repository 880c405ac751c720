// One WebSocket connection on /ws as the hub sees it (its role, limits and subscriptions), and what the hub alone
// keeps about a camera (its last status message and when it was last heard).
import { randomUUID } from 'node:crypto';
import type { WebSocket } from 'ws';
import type { Role, Status } from '@roundel/protocol';
import type { CameraBudget } from '../camera-budget.ts';
import type { RateLimiter } from '../limits.ts';

export type Stream = 'poses' | 'cameras' | 'events';

export interface Session {
  id: string;
  ws: WebSocket;
  role: Role | null;
  admin: boolean;
  deviceId: string | null;
  slot: string | null;
  limiter: RateLimiter | null;
  helloTimer: NodeJS.Timeout | null;
  /** Consumers authenticated with the read token (closed when it is rotated). */
  viaReadToken: boolean;
  /** Cameras: their share of the hub's time. */
  budget: CameraBudget | null;
  /** Cameras before a full clock sample: hub receive − camera send time of the first accepted frame or ping, ms. */
  sendOffsetMs: number | null;
  /** Consumers: which targets' poses, and which streams. */
  targets: 'all' | Set<string>;
  /** The subscribed target ids, sorted and joined: consumers with the same key share one serialised message. */
  targetsKey: string;
  streams: Set<Stream>;
  closing: boolean;
}

/**
 * What only the hub knows about a camera (by deviceId): its name, the last `status` it sent (state, fps, stream size,
 * battery; kept after it disconnects) and when it was last heard. Its state, targets in view and clock are the
 * coordinator's (read through the port).
 */
export interface CameraRuntime {
  deviceId: string;
  name?: string;
  status: Status | null;
  lastSeenMs: number | null;
}

/** The connections of one hub, by what they are. */
export interface SessionTables {
  /** Every /ws connection, authenticated or not. */
  all: Set<Session>;
  /** Live camera session by deviceId. */
  cameras: Map<string, Session>;
  /** Authenticated dashboards and robots (kept apart so publishing does not walk every camera). */
  consumers: Set<Session>;
  /** Per camera deviceId, connected or not. */
  runtime: Map<string, CameraRuntime>;
}

export function newSessionTables(): SessionTables {
  return { all: new Set(), cameras: new Map(), consumers: new Set(), runtime: new Map() };
}

/** A socket that has not said hello yet. */
export function newSession(ws: WebSocket): Session {
  return {
    id: randomUUID(),
    ws,
    role: null,
    admin: false,
    deviceId: null,
    slot: null,
    limiter: null,
    helloTimer: null,
    viaReadToken: false,
    budget: null,
    sendOffsetMs: null,
    targets: 'all',
    targetsKey: '*',
    streams: new Set(),
    closing: false,
  };
}

/** Connected dashboards. */
export function dashboards(t: SessionTables): Session[] {
  return [...t.consumers].filter((s) => s.role === 'dashboard');
}

/** Slots that hold a connected camera now. */
export function cameraSlots(t: SessionTables): string[] {
  return [...t.cameras.values()].flatMap((cs) => (cs.slot ? [cs.slot] : []));
}
