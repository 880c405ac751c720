import { existsSync, readFileSync, statSync } from 'node:fs';
import { afterEach, describe, expect, it } from 'vitest';
import { connectCamera, connectDashboard, connectRobot, detections, sleep, startHub, type TestHub } from './hub-helpers.ts';

let hub: TestHub | undefined;
afterEach(async () => {
  await hub?.dispose();
  hub = undefined;
});

/** Sends detections from a camera every `everyMs` until the returned function is called. */
function feed(cam: Awaited<ReturnType<typeof connectCamera>>, everyMs = 10, positionCam: [number, number, number] = [0.1, 0.1, 2]) {
  let f = 0;
  const t = setInterval(() => cam.send(detections(f++, positionCam)), everyMs);
  return () => clearInterval(t);
}

describe('consumers', () => {
  it('a robot subscribed to one target gets only that target; streams filter what a dashboard gets', async () => {
    hub = await startHub();
    const a = await connectCamera(hub, 'pa', 'r0c0');
    const b = await connectCamera(hub, 'pb', 'r1c1');
    const stopA = feed(a, 10, [0.1, 0.1, 2]);
    const stopB = feed(b, 10, [-0.1, 0.2, 2]);
    const all = await connectRobot(hub);
    const first = await all.next(
      (m) =>
        m.type === 'poses' &&
        new Set(all.messages.filter((x) => x.type === 'poses').flatMap((x) => (x.targets as { targetId: string }[]).map((t) => t.targetId)))
          .size >= 2,
    );
    void first;
    const ids = [
      ...new Set(
        all.messages.filter((x) => x.type === 'poses').flatMap((x) => (x.targets as { targetId: string }[]).map((t) => t.targetId)),
      ),
    ].sort();
    expect(ids.length).toBe(2);
    const one = await connectRobot(hub);
    one.send({ type: 'subscribe', targets: [ids[0]] });
    await one.next('ack');
    const from = one.messages.length;
    await sleep(300);
    const got = one.messages
      .slice(from)
      .filter((m) => m.type === 'poses')
      .flatMap((m) => (m.targets as { targetId: string }[]).map((t) => t.targetId));
    expect(got.length).toBeGreaterThan(3);
    expect(new Set(got)).toEqual(new Set([ids[0]]));

    const d = await connectDashboard(hub);
    d.send({ type: 'subscribe', targets: 'all', streams: ['events'] });
    await d.next('ack');
    const dFrom = d.messages.length;
    await sleep(200);
    expect(d.messages.slice(dFrom).filter((m) => m.type === 'poses' || m.type === 'cameras')).toEqual([]);
    stopA();
    stopB();
    for (const c of [a, b, all, one, d]) c.close();
  });

  it('backpressure: poses for a consumer that stops reading are dropped, others keep getting them', async () => {
    hub = await startHub({ tls: false, maxBufferedBytes: 4096, cameraRatePerS: 100_000, cameraBudgetMsPerS: 1000 });
    const admin = await connectDashboard(hub);
    admin.send({ type: 'setSettings', requestId: 'cap', detector: { maxTargets: 200 } });
    await admin.next((m) => m.type === 'ack' && m.requestId === 'cap');
    admin.close();
    const cam = await connectCamera(hub, 'pp', 'r0c0');
    const slow = await connectRobot(hub);
    const fast = await connectRobot(hub);
    // Stop reading from the slow socket: the kernel buffers fill, then the hub's send buffer.
    (slow.ws as unknown as { _socket: { pause(): void } })._socket.pause();
    const big = detections(0) as unknown as { targets: unknown[] };
    big.targets = Array.from({ length: 200 }, (_, i) => ({
      ...detections(0).targets[0],
      positionCam: [0.5 * (i % 20) - 5, 0.5 * Math.floor(i / 20) - 2.5, 2],
    }));
    // Send until the hub starts dropping for the slow socket (its kernel buffers hold a few MB), then 50 frames more.
    let f = 0,
      extra = -1;
    while (f < 2000 && extra !== 0) {
      cam.send({ ...big, frameId: f, captureTimeMs: Date.now() });
      f++;
      if (extra > 0) extra--;
      if (f % 10 === 0) {
        const sent = Date.now() + f / 1e4;
        cam.send({ type: 'ping', clientTimeMs: sent });
        await cam.next((m) => m.type === 'pong' && m.clientTimeMs === sent, 20_000);
        if (extra < 0 && hub.stats.droppedPoses > 0) extra = 50;
      }
    }
    expect(hub.stats.droppedPoses).toBeGreaterThan(0);
    await sleep(200);
    // The reading consumer got a poses message for (nearly) every frame.
    expect(fast.messages.filter((m) => m.type === 'poses').length).toBeGreaterThan(f - 20);
    expect(fast.closed).toBeNull();
    for (const c of [cam, slow, fast]) c.close();
  });

  it('settings changes reach every camera; bad ones are refused with badSettings', async () => {
    hub = await startHub();
    const cam = await connectCamera(hub, 'ps', 'r0c0');
    const d = await connectDashboard(hub);
    d.send({ type: 'setSettings', requestId: 'x', detector: { maxFps: 15 }, handoff: { edgeThreshold: 0.25 } });
    expect(await d.next('ack')).toMatchObject({ ref: 'setSettings', requestId: 'x' });
    const s = await cam.next('settings');
    expect(s.settings).toMatchObject({ detector: { maxFps: 15 }, handoff: { edgeThreshold: 0.25 } });
    // Inconsistent within the message: badSettings too (server/README.md).
    d.send({ type: 'setSettings', detector: { innerDiameterM: 0.2, outerDiameterM: 0.1 } });
    expect(await d.next('error')).toMatchObject({
      code: 'badSettings',
      message: expect.stringContaining('innerDiameterM < outerDiameterM'),
    });
    // Inconsistent with the current outer diameter (0.122 m): the hub refuses it.
    d.send({ type: 'setSettings', detector: { innerDiameterM: 0.2 } });
    expect(await d.nextNew((m) => m.type === 'error' && m.code === 'badSettings')).toMatchObject({
      message: expect.stringContaining('innerDiameterM'),
    });
    // The printed ID set: 10-bit codes at Hamming distance 2 reach the cameras; 8 bits at distance 6 give no IDs.
    d.send({ type: 'setSettings', requestId: 'ids', detector: { idBits: 10, idMinHamming: 2 } });
    expect(await d.next((m) => m.type === 'ack' && m.requestId === 'ids')).toBeTruthy();
    const withIds = (m: { type: string; settings?: unknown }) =>
      m.type === 'settings' && (m.settings as { detector: { idBits: number } }).detector.idBits === 10;
    expect((await cam.next(withIds)).settings).toMatchObject({ detector: { idBits: 10, idMinHamming: 2, maxFps: 15 } });
    d.send({ type: 'setSettings', detector: { idBits: 8, idMinHamming: 6 } });
    expect(await d.nextNew((m) => m.type === 'error' && m.code === 'badSettings')).toMatchObject({
      message: expect.stringMatching(/8-bit codes at Hamming distance 6 give no IDs/),
    });
    d.send({ type: 'setSettings', detector: { idBits: 13 } });
    expect(await d.nextNew((m) => m.type === 'error')).toMatchObject({ message: expect.stringContaining('idBits') });
    // nothing of the refused changes was kept
    d.send({ type: 'setSettings', requestId: 'fps', detector: { maxFps: 20 } });
    expect(await d.next((m) => m.type === 'ack' && m.requestId === 'fps')).toBeTruthy();
    const at20 = (m: { type: string; settings?: unknown }) =>
      m.type === 'settings' && (m.settings as { detector: { maxFps: number } }).detector.maxFps === 20;
    expect((await cam.next(at20)).settings).toMatchObject({ detector: { idBits: 10, idMinHamming: 2, maxFps: 20, innerDiameterM: 0.05 } });
    expect(cam.messages.filter((m) => m.type === 'settings')).toHaveLength(3); // the refused changes sent nothing
    cam.close();
    d.close();
  });

  it('recording writes every published pose to CSV and MCAP in the data directory', async () => {
    hub = await startHub();
    const cam = await connectCamera(hub, 'pr', 'r0c0');
    const d = await connectDashboard(hub);
    d.send({ type: 'recording', action: 'start', requestId: 'rec' });
    expect(await d.next((m) => m.type === 'ack' && m.ref === 'recording')).toBeTruthy();
    const config = await d.next((m) => m.type === 'config' && (m.recording as { active: boolean }).active);
    const mcapPath = (config.recording as { path: string }).path;
    d.send({ type: 'recording', action: 'start' });
    expect(await d.next('error')).toMatchObject({ code: 'recordingFailed' });
    const stop = feed(cam);
    const robot = await connectRobot(hub);
    await robot.next('poses');
    await sleep(200);
    stop();
    d.send({ type: 'recording', action: 'stop' });
    await d.nextNew((m) => m.type === 'ack' && m.ref === 'recording');
    const csvPath = mcapPath.replace(/\.mcap$/, '.csv');
    expect(existsSync(mcapPath)).toBe(true);
    expect(statSync(mcapPath).size).toBeGreaterThan(100);
    const rows = readFileSync(csvPath, 'utf8').trim().split('\n');
    expect(rows[0]).toMatch(/^time_ms,target,x,y,z/);
    expect(rows.length).toBeGreaterThan(5);
    expect(mcapPath.startsWith(hub.dataDir)).toBe(true);
    cam.close();
    d.close();
    robot.close();
  });

  it('a four-marker world frame moves the published poses onto the measured rectangle', async () => {
    hub = await startHub({ cameraRatePerS: 100_000 });
    const cam = await connectCamera(hub, 'pw', 'r0c0');
    const d = await connectDashboard(hub);
    const robot = await connectRobot(hub);
    // Four markers on a 0.8 × 0.5 m rectangle, seen by the origin camera (camera frame: x right, y down).
    const corners: [number, number, number][] = [
      [-0.3, 0.2, 2],
      [0.5, 0.2, 2],
      [-0.3, -0.3, 2],
      [0.5, -0.3, 2],
    ];
    let f = 0;
    const frame = () => {
      const m = detections(f++) as unknown as { targets: { positionCam: number[] }[] };
      const t0 = m.targets[0];
      m.targets = corners.map((p) => ({ ...t0, positionCam: p }));
      cam.send(m);
    };
    for (let i = 0; i < 10; i++) {
      frame();
      await sleep(10);
    }
    const poses = await robot.next((m) => m.type === 'poses' && (m.targets as unknown[]).length === 4);
    const byPos = poses.targets as { targetId: string; position: number[] }[];
    // World positions of the four (camera at the origin looking down): x = xc, y = −yc.
    const idAt = (x: number, y: number) =>
      byPos.find((p) => Math.abs(p.position[0] - x) < 0.01 && Math.abs(p.position[1] - y) < 0.01)!.targetId;
    const ids = [idAt(-0.3, -0.2), idAt(0.5, -0.2), idAt(-0.3, 0.3), idAt(0.5, 0.3)];
    d.send({
      type: 'setWorldFrame',
      requestId: 'wf',
      worldFrame: { source: 'fourMarkers', originSlot: 'r0c0', targetIds: ids, sizeM: [0.8, 0.5] },
    });
    const reply = await d.next((m) => (m.type === 'ack' && m.ref === 'setWorldFrame') || m.type === 'error');
    expect(reply).toMatchObject({ type: 'ack' });
    const from = robot.messages.length;
    for (let i = 0; i < 10; i++) {
      frame();
      await sleep(10);
    }
    await robot.next((m) => m.type === 'poses', 2000, from);
    await sleep(50);
    // The tracks jump to the new frame (and may get new ids): check where the four are now.
    const after = robot.messages
      .slice(from)
      .filter((m) => m.type === 'poses')
      .pop()!.targets as { targetId: string; position: number[] }[];
    const expected = [
      [0, 0],
      [0.8, 0],
      [0, 0.5],
      [0.8, 0.5],
    ];
    for (const [x, y] of expected) {
      expect(
        after.some((p) => Math.abs(p.position[0] - x) < 0.01 && Math.abs(p.position[1] - y) < 0.01),
        `${x},${y}`,
      ).toBe(true);
    }
    d.send({
      type: 'setWorldFrame',
      worldFrame: { source: 'fourMarkers', originSlot: 'r0c0', targetIds: ['t90', 't91', 't92', 't93'], sizeM: [1, 1] },
    });
    expect(await d.next('error')).toMatchObject({ code: 'badWorldFrame' });
    cam.close();
    d.close();
    robot.close();
  });

  it('moveCamera onto an occupied slot swaps the two phones, and both keep producing poses from their new slots', async () => {
    hub = await startHub();
    const a = await connectCamera(hub, 'swap-a', 'r0c0');
    const b = await connectCamera(hub, 'swap-b', 'r0c1');
    const d = await connectDashboard(hub);
    d.send({ type: 'moveCamera', deviceId: 'swap-a', slot: 'r0c1' });
    await d.next((m) => m.type === 'ack' && m.ref === 'moveCamera');
    expect(await a.next('slotAssigned')).toMatchObject({ slot: 'r0c1' });
    expect(await b.next('slotAssigned')).toMatchObject({ slot: 'r0c0' });
    const robot = await connectRobot(hub);
    const stopA = feed(a, 10, [0.1, 0.1, 2]);
    const stopB = feed(b, 10, [-0.2, 0.1, 2]);
    await sleep(300);
    stopA();
    stopB();
    const cams = new Set(
      robot.messages.filter((m) => m.type === 'poses').flatMap((m) => (m.targets as { cameras: string[] }[]).flatMap((t) => t.cameras)),
    );
    expect(cams).toEqual(new Set(['r0c0', 'r0c1']));
    const config = await d.next(
      (m) =>
        m.type === 'config' &&
        (m.slots as { slot: string; deviceId: string | null }[]).some((x) => x.slot === 'r0c1' && x.deviceId === 'swap-a'),
    );
    expect((config.slots as { slot: string; deviceId: string | null }[]).find((x) => x.slot === 'r0c0')!.deviceId).toBe('swap-b');
    for (const c of [a, b, d, robot]) c.close();
  });
});
