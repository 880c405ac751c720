// Automatic registration through the real hub: createHub on port 0, simulated phones (with placement errors) on real
// WebSockets, a dashboard sending startRegistration → (marker wanded through the overlap) → acceptRegistration.
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { PROTOCOL_VERSION, type RegistrationMessage, type Config } from '@roundel/protocol';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import WebSocket from 'ws';
import { createHub, createLogger, type Hub } from '../index.ts';
import { playRealtime, SimWorld, waypointsPath, WsCamera } from '../sim/index.ts';
import { lineWandPoints, trueFloorPose } from './registration-harness.ts';
import { floorPoseOf } from './registration.ts';

const ADMIN = 'reg-test-admin-token-0123456789';
let hub: Hub;
let dataDir: string;

beforeEach(async () => {
  dataDir = mkdtempSync(join(tmpdir(), 'roundel-reg-hub-'));
  hub = await createHub({ port: 0, host: '127.0.0.1', dataDir, adminToken: ADMIN, logger: createLogger('warn', () => {}) });
});
afterEach(async () => {
  await hub?.close();
  rmSync(dataDir, { recursive: true, force: true });
});

describe('automatic registration through the real hub', () => {
  it('start → collect → accept stores the registered poses (recovering the placement error) and reports progress to the dashboard', async () => {
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      seed: 4,
      startTimeMs: Date.now() + 1500,
      placementErrors: { maxYawDeg: 1, maxPositionM: 0.01, seed: 6 },
      targets: [{ path: waypointsPath(lineWandPoints(2), 1, 0.3) }],
    });
    const progress: RegistrationMessage[] = [];
    const errors: string[] = [];
    let config: Config | undefined;
    const acks = new Map<string, () => void>();
    const acked = (id: string) => new Promise<void>((r) => acks.set(id, r));
    const dash = await new Promise<WebSocket>((resolve, reject) => {
      const ws = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
      ws.on('open', () => ws.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token: ADMIN })));
      ws.on('message', (d) => {
        const m = JSON.parse(String(d));
        if (m.type === 'welcome') resolve(ws);
        if (m.type === 'ack' && typeof m.requestId === 'string') acks.get(m.requestId)?.();
        if (m.type === 'registration') progress.push(m);
        if (m.type === 'config') config = m;
        if (m.type === 'error') errors.push(`${m.code}: ${m.message}`);
      });
      ws.on('error', reject);
    });
    const g = acked('g');
    dash.send(JSON.stringify({ type: 'setGrid', requestId: 'g', grid: world.grid() }));
    await g;
    const commands: string[] = [];
    const cams = world.cameras.map(
      (c) => new WsCamera(world, c, { url: hub.wsUrl, token: ADMIN, onCommand: (type) => commands.push(`${type} ${c.slotId}`) }),
    );
    await Promise.all(cams.map((c) => c.connect()));
    // Accepting before anything was collected is refused, naming what is missing.
    dash.send(JSON.stringify({ type: 'acceptRegistration', requestId: 'a0' }));
    const st = acked('s');
    dash.send(JSON.stringify({ type: 'startRegistration', requestId: 's' }));
    await st;
    await new Promise((r) => setTimeout(r, Math.max(0, world.startTimeMs - Date.now())));
    await playRealtime(world, cams, 6_000);
    const a = acked('a');
    dash.send(JSON.stringify({ type: 'acceptRegistration', requestId: 'a' }));
    await a;
    await new Promise((r) => setTimeout(r, 200));
    for (const c of cams) c.close();
    dash.close();

    expect(errors.some((e) => /acceptRegistration: no registration is running/.test(e))).toBe(true);
    expect(errors.filter((e) => !/no registration is running/.test(e))).toEqual([]);
    expect(cams.flatMap((c) => c.errors)).toEqual([]);
    // Every camera ran while collecting: nothing was paused.
    expect(commands.filter((c) => c.startsWith('pause'))).toEqual([]);
    const collecting = progress.filter((m) => m.state === 'collecting');
    expect(collecting.length).toBeGreaterThan(5);
    expect(collecting[0].overlaps[0].pairs).toBe(0);
    const final = progress[progress.length - 1];
    expect(final.state).toBe('accepted');
    expect(final.ready).toBe(true);
    const ov = final.overlaps[0];
    const pose = final.cameras.find((c) => c.slot === 'r0c1')!.worldFromCamera;
    const got = floorPoseOf(pose),
      truth = trueFloorPose(world, 'r0c1');
    const yawErrDeg = (Math.abs(got.theta - truth.theta) * 180) / Math.PI,
      posErrM = Math.hypot(got.tx - truth.tx, got.ty - truth.ty);
    console.log(
      `hub registration: ${ov.pairs} pairs (${ov.inliers} inliers), spread ${(ov.spreadM * 1000).toFixed(0)} mm, residual ${((ov.residualRmsM ?? NaN) * 1000).toFixed(2)} mm; r0c1 error yaw ${yawErrDeg.toFixed(4)}°, position ${(posErrM * 1000).toFixed(2)} mm`,
    );
    expect(yawErrDeg).toBeLessThan(0.2);
    expect(posErrM).toBeLessThan(0.005);
    // Stored as the slot's registration: persisted and in the config the dashboard sees.
    const stored = JSON.parse(readFileSync(join(dataDir, 'registrations.json'), 'utf8'));
    expect(stored.r0c1.t[0]).toBeCloseTo(pose.t[0], 9);
    expect(config!.slots.find((s) => s.slot === 'r0c1')!.worldFromCamera!.t[0]).toBeCloseTo(pose.t[0], 9);
  }, 30_000);
});
