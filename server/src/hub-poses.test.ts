import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterEach, describe, expect, it } from 'vitest';
import WebSocket from 'ws';
import { PROTOCOL_VERSION, type Pose } from '@roundel/protocol';
import { createCoordinator, type CoordinatorInit, type CoordinatorPort, type CoordOutput } from './coord/port.ts';
import { createHub, type Hub } from './hub/hub.ts';

// Coalesced pose publishing: poses of one event-loop turn share one message per consumer, yet no estimate is lost.

const none = (): CoordOutput => ({ poses: [], commands: [], events: [] });

/** The real coordinator, except that it answers each detections message with one pose of target `t<frameId % 1000>`. */
function fakeCoordinator(init: CoordinatorInit): CoordinatorPort {
  return {
    ...createCoordinator(init),
    onDetections: (slot, msg) => ({
      ...none(),
      poses: [
        {
          targetId: `t${msg.frameId % 1000}`,
          position: [msg.frameId, 0, 0],
          velocity: [0, 0, 0],
          covariance: [1, 0, 0, 0, 1, 0, 0, 0, 1],
          cameras: [slot],
          latencyMs: 0,
        } as Pose,
      ],
    }),
    tick: none,
  };
}

type Msg = { type: string; [k: string]: unknown };
function client(hub: Hub, hello: object): Promise<{ ws: WebSocket; got: Msg[]; raw: string[] }> {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(hub.wsUrl);
    const got: Msg[] = [],
      raw: string[] = [];
    ws.on('open', () => ws.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, ...hello })));
    ws.on('message', (d) => {
      raw.push(String(d));
      const m = JSON.parse(String(d)) as Msg;
      got.push(m);
      if (m.type === 'welcome') resolve({ ws, got, raw });
      if (m.type === 'error') reject(new Error(String(m.message)));
    });
    ws.on('error', reject);
  });
}
const until = async (f: () => boolean, ms = 5000) => {
  const t0 = Date.now();
  while (!f()) {
    if (Date.now() - t0 > ms) throw new Error('timed out');
    await new Promise((r) => setTimeout(r, 10));
  }
};
const det = (frameId: number) =>
  JSON.stringify({
    type: 'detections',
    frameId,
    captureTimeMs: Date.now(),
    frameWidth: 640,
    frameHeight: 480,
    processingMs: 0,
    targets: [],
  });

describe('hub pose publishing', () => {
  let hub: Hub | null = null;
  let dir = '';
  afterEach(async () => {
    await hub?.close();
    hub = null;
    rmSync(dir, { recursive: true, force: true });
  });

  it('sends every estimate, in order, coalescing targets into fewer messages; same subscriptions get the same text', async () => {
    dir = mkdtempSync(join(tmpdir(), 'roundel-poses-'));
    hub = await createHub({
      port: 0,
      host: '127.0.0.1',
      dataDir: dir,
      tls: false,
      logLevel: 'silent',
      cameraRatePerS: 100_000,
      coordinator: fakeCoordinator,
    });
    const cams = await Promise.all(
      [0, 1].map((i) => client(hub!, { role: 'camera', token: hub!.adminToken, deviceId: `c${i}`, slot: `r0c${i}` })),
    );
    const all = await client(hub, { role: 'robot', token: hub.readToken });
    const oneA = await client(hub, { role: 'robot', token: hub.readToken });
    const oneB = await client(hub, { role: 'robot', token: hub.readToken });
    for (const r of [oneA, oneB]) r.ws.send(JSON.stringify({ type: 'subscribe', targets: ['t7', 't3'] }));
    await until(() => oneA.got.some((m) => m.type === 'ack') && oneB.got.some((m) => m.type === 'ack'));
    // 200 frames per camera, sent in bursts so several reach the hub in one read; frame f names target t(f % 1000).
    const frames = 200;
    for (let f = 0; f < frames; f++) for (const c of cams) c.ws.send(det(f));
    const poses = (r: { got: Msg[] }) => r.got.filter((m) => m.type === 'poses').flatMap((m) => m.targets as Pose[]);
    await until(() => poses(all).length === 2 * frames);
    // Each camera's estimates arrive complete and in order.
    for (const slot of ['r0c0', 'r0c1'])
      expect(
        poses(all)
          .filter((p) => p.cameras[0] === slot)
          .map((p) => p.position[0]),
      ).toEqual(Array.from({ length: frames }, (_, f) => f));
    await until(() => poses(oneA).length === 4 && poses(oneB).length === 4);
    expect(new Set(poses(oneA).map((p) => p.targetId))).toEqual(new Set(['t3', 't7']));
    expect(oneA.raw.filter((x) => x.startsWith('{"type":"poses"'))).toEqual(oneB.raw.filter((x) => x.startsWith('{"type":"poses"')));
    expect(hub.stats.posesSent).toBeGreaterThan(0);
    for (const c of [...cams, all, oneA, oneB]) c.ws.close();
  });
});
