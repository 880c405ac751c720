import { existsSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterEach, describe, expect, it } from 'vitest';
import { connect, connectCamera, connectDashboard, sleep, startHub, tempDir, type TestHub } from './hub-helpers.ts';

const calibration = {
  width: 1280,
  height: 720,
  fx: 1010.5,
  fy: 1009.8,
  cx: 641.2,
  cy: 358.9,
  k1: 0.05,
  k2: -0.1,
  p1: 0.001,
  p2: -0.0005,
  k3: 0.02,
  rms: 0.21,
  views: 14,
  createdAt: '2026-12-12T10:00:00.000Z',
};

let dirs: string[] = [];
afterEach(() => {
  for (const d of dirs) rmSync(d, { recursive: true, force: true });
  dirs = [];
});

async function configure(hub: TestHub) {
  const d = await connectDashboard(hub);
  d.send({
    type: 'setGrid',
    requestId: 'g',
    grid: { rows: 2, cols: 3, spacingM: [1.2, 0.9], offsetsM: { r1c2: [2.5, -1] }, cameraHeightM: 2.4 },
  });
  await d.next((m) => m.type === 'ack' && m.ref === 'setGrid');
  d.send({ type: 'setSettings', requestId: 's', handoff: { edgeThreshold: 0.2, pauseAfterMisses: 30 } });
  await d.next((m) => m.type === 'ack' && m.ref === 'setSettings');
  d.send({
    type: 'setWorldFrame',
    requestId: 'w',
    worldFrame: { source: 'manual', originSlot: 'r0c0', transform: { theta: 0.5, tx: 1, ty: -2 } },
  });
  await d.next((m) => m.type === 'ack' && m.ref === 'setWorldFrame');
  const cam = await connectCamera(hub, 'phone-1', 'r1c2', { name: 'Pixel' });
  cam.send({ type: 'status', state: 'active', fps: 30, msPerFrame: 4, resolution: { width: 1280, height: 720 } });
  cam.send({ type: 'calibration', calibration });
  await cam.next((m) => m.type === 'ack' && m.ref === 'calibration');
  cam.close();
  d.close();
}

describe('persistence', () => {
  it('a restart restores grid, slots, calibrations, world frame, settings and tokens', async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    const first = await startHub({ dataDir });
    const tokens = { admin: first.adminToken, read: first.readToken, join: first.joinToken('r1c2') };
    const ca = first.caCert;
    await configure(first);
    await first.close();

    const second = await startHub({ dataDir });
    expect(second.adminToken).toBe(tokens.admin);
    expect(second.readToken).toBe(tokens.read);
    expect(second.joinToken('r1c2')).toBe(tokens.join);
    expect(second.caCert).toBe(ca);
    const d = await connectDashboard(second);
    const config = await d.next('config');
    expect(config.grid).toEqual({ rows: 2, cols: 3, spacingM: [1.2, 0.9], offsetsM: { r1c2: [2.5, -1] }, cameraHeightM: 2.4 });
    expect((config.settings as { handoff: { edgeThreshold: number; pauseAfterMisses: number } }).handoff).toMatchObject({
      edgeThreshold: 0.2,
      pauseAfterMisses: 30,
    });
    expect(config.worldFrame).toEqual({ source: 'manual', originSlot: 'r0c0', transform: { theta: 0.5, tx: 1, ty: -2 } });
    const slot = (config.slots as { slot: string; deviceId: string | null; offsetM: number[] }[]).find((s) => s.slot === 'r1c2');
    expect(slot).toMatchObject({ deviceId: 'phone-1', offsetM: [2.5, -1] });
    // The world frame is applied again: the origin camera sits at the transform's translation.
    const origin = (config.slots as { slot: string; worldFromCamera: { t: number[] } }[]).find((s) => s.slot === 'r0c0')!;
    expect(origin.worldFromCamera.t[0]).toBeCloseTo(1, 9);
    expect(origin.worldFromCamera.t[1]).toBeCloseTo(-2, 9);
    expect(origin.worldFromCamera.t[2]).toBeCloseTo(2.4, 9);
    const cameras = await d.next('cameras');
    expect(cameras.cameras).toEqual([
      expect.objectContaining({ deviceId: 'phone-1', slot: 'r1c2', connected: false, name: 'Pixel', calibration }),
    ]);

    // The phone reconnects without naming a slot: it gets r1c2 back and its calibration in the welcome.
    const cam = await connect(second, { role: 'camera', token: second.joinToken('any'), deviceId: 'phone-1' });
    expect(cam.messages[0]).toMatchObject({ slot: 'r1c2', calibration });
    cam.close();
    d.close();
    await second.close();
  });

  it('a corrupt file is reported, kept aside as <name>.corrupt-<time>, and restored from its backup; with a corrupt backup too only that file starts from defaults', async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    const first = await startHub({ dataDir });
    await configure(first);
    await first.close();
    const startQuietly = async () => {
      const stderr: string[] = [];
      const write = process.stderr.write.bind(process.stderr);
      process.stderr.write = ((chunk: string) => (stderr.push(String(chunk)), true)) as typeof process.stderr.write;
      try {
        return { hub: await startHub({ dataDir }), stderr: stderr.join('') };
      } finally {
        process.stderr.write = write;
      }
    };
    writeFileSync(join(dataDir, 'grid.json'), '{"rows": 2, "cols": ');
    const second = await startQuietly();
    expect(second.stderr).toMatch(/grid\.json is corrupt .*restored it from its backup .*grid\.json\.bak/);
    const aside = readdirSync(dataDir).filter((f) => f.startsWith('grid.json.corrupt-'));
    expect(aside).toHaveLength(1);
    expect(readFileSync(join(dataDir, aside[0]), 'utf8')).toBe('{"rows": 2, "cols": ');
    expect(second.hub.corruptFiles).toEqual([expect.objectContaining({ name: 'grid.json', restoredFrom: join(dataDir, 'grid.json.bak') })]);
    let d = await connectDashboard(second.hub);
    expect((await d.next('config')).grid).toEqual({
      rows: 2,
      cols: 3,
      spacingM: [1.2, 0.9],
      offsetsM: { r1c2: [2.5, -1] },
      cameraHeightM: 2.4,
    });
    d.close();
    await second.hub.close();

    // Both copies corrupt: the default grid, grown so that phone-1's slot r1c2 still exists; other files read normally.
    writeFileSync(join(dataDir, 'grid.json'), '{"rows": 2, "cols": ');
    writeFileSync(join(dataDir, 'grid.json.bak'), '[');
    const third = await startQuietly();
    expect(third.stderr).toMatch(/grid\.json is corrupt .*its backup is corrupt too .*started with defaults for grid\.json/);
    expect(third.stderr).toMatch(/default grid was made 2 × 3/);
    expect(third.hub.corruptFiles.map((c) => c.name)).toEqual(['grid.json']);
    d = await connectDashboard(third.hub);
    const config = await d.next('config');
    expect(config.grid).toEqual({ rows: 2, cols: 3, spacingM: [1, 1] });
    expect((config.slots as { slot: string; deviceId: string | null }[]).find((s) => s.slot === 'r1c2')?.deviceId).toBe('phone-1');
    expect(config.worldFrame).toMatchObject({ source: 'manual' });
    expect((config.settings as { handoff: { edgeThreshold: number } }).handoff.edgeThreshold).toBe(0.2);
    d.close();
    await third.hub.close();
  });

  it('a file that parses but fails its schema is also kept aside', async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    writeFileSync(join(dataDir, 'slots.json'), JSON.stringify({ 'phone-1': 'kitchen' }));
    const write = process.stderr.write.bind(process.stderr);
    process.stderr.write = (() => true) as typeof process.stderr.write;
    let hub: TestHub;
    try {
      hub = await startHub({ dataDir });
    } finally {
      process.stderr.write = write;
    }
    expect(hub.corruptFiles).toEqual([expect.objectContaining({ name: 'slots.json' })]);
    expect(readdirSync(dataDir).some((f) => f.startsWith('slots.json.corrupt-'))).toBe(true);
    await hub.close();
  });

  it("settings from an older hub take the new fields' defaults; an ID set with no IDs is kept aside", async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    const old = {
      detector: {
        outerDiameterM: 0.2,
        innerDiameterM: 0.08,
        maxTargets: 1000,
        track: true,
        fullScanEvery: 10,
        minOuterPixels: 20,
        pixelNoisePx: 0.1,
        idealWidth: 1280,
        idealHeight: 720,
        maxFps: 30,
      },
    };
    writeFileSync(join(dataDir, 'settings.json'), JSON.stringify(old));
    let hub = await startHub({ dataDir });
    expect(hub.corruptFiles).toEqual([]);
    let d = await connectDashboard(hub);
    expect(((await d.next('config')).settings as { detector: unknown }).detector).toMatchObject({
      outerDiameterM: 0.2,
      idBits: 8,
      idMinHamming: 1,
    });
    d.close();
    await hub.close();
    writeFileSync(join(dataDir, 'settings.json'), JSON.stringify({ detector: { ...old.detector, idBits: 8, idMinHamming: 7 } }));
    const stderr: string[] = [];
    const write = process.stderr.write.bind(process.stderr);
    process.stderr.write = ((chunk: string) => (stderr.push(String(chunk)), true)) as typeof process.stderr.write;
    try {
      hub = await startHub({ dataDir });
    } finally {
      process.stderr.write = write;
    }
    expect(stderr.join('')).toMatch(/8-bit codes at Hamming distance 7 give no IDs/);
    // The backup written when the good file was read holds the last good settings.
    expect(hub.corruptFiles).toEqual([
      expect.objectContaining({ name: 'settings.json', restoredFrom: join(dataDir, 'settings.json.bak') }),
    ]);
    d = await connectDashboard(hub);
    expect(((await d.next('config')).settings as { detector: unknown }).detector).toMatchObject({
      outerDiameterM: 0.2,
      idBits: 8,
      idMinHamming: 1,
    });
    d.close();
    await hub.close();
  });

  it('writes are atomic: no temp files are left and files are complete JSON', async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    const hub = await startHub({ dataDir });
    const d = await connectDashboard(hub);
    for (let i = 1; i <= 20; i++) d.send({ type: 'setGrid', grid: { rows: 1 + (i % 3), cols: 2, spacingM: [i / 10, 1] } });
    while (d.messages.filter((m) => m.type === 'ack').length < 20) await sleep(20);
    expect(readdirSync(dataDir).filter((f) => f.includes('.tmp-'))).toEqual([]);
    expect(JSON.parse(readFileSync(join(dataDir, 'grid.json'), 'utf8'))).toEqual({ rows: 3, cols: 2, spacingM: [2, 1] });
    d.close();
    await hub.close();
  });

  it('stored registrations (measured camera poses) override the grid layout after a restart', async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    const pose = { R: [0, 1, 0, 1, 0, 0, 0, 0, -1], t: [3.5, -0.25, 2.1] };
    writeFileSync(join(dataDir, 'registrations.json'), JSON.stringify({ r0c1: pose }));
    const hub = await startHub({ dataDir });
    const d = await connectDashboard(hub);
    const config = await d.next('config');
    const slots = config.slots as { slot: string; worldFromCamera: unknown }[];
    expect(slots.find((x) => x.slot === 'r0c1')!.worldFromCamera).toEqual(pose);
    expect(slots.find((x) => x.slot === 'r0c0')!.worldFromCamera).toEqual({ R: [1, 0, 0, 0, -1, 0, 0, 0, -1], t: [0, 0, 2] });
    expect(hub.corruptFiles).toEqual([]);
    d.close();
    await hub.close();
  });
});
