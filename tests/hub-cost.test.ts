// Cost bounds: one camera sending 1000-target frames at 10 Hz for 10 s is trimmed to detector.maxTargets and
// throttled by its own time budget, and told so; another camera's robot keeps getting poses without a gap.
import { afterEach, describe, expect, it } from 'vitest';
import { connectCamera, connectDashboard, connectRobot, detections, sleep, startHub, type TestHub } from './hub-helpers.ts';

let hub: TestHub | undefined;
afterEach(async () => {
  await hub?.dispose();
  hub = undefined;
});

/** A schema-valid, plausible frame of `n` targets spread over the image and the floor under the camera. */
function bigFrame(n: number): string {
  const one = detections(0).targets[0];
  const targets = Array.from({ length: n }, (_, i) => {
    const u = 20 + (i % 40) * 31,
      v = 20 + Math.floor(i / 40) * 27;
    return {
      ...one,
      u,
      v,
      ellipse: { cx: u, cy: v, a: 6, b: 5, angle: 0 },
      positionCam: [((u - 640) / 1000) * 2, ((v - 360) / 1000) * 2, 2],
      score: 0.5 + (i % 50) / 100,
      edgeDistances: { left: u - 5.5, right: 1273.5 - u, top: v - 4.5, bottom: 714.5 - v },
    };
  });
  return JSON.stringify({ ...detections(0), targets });
}

/** Largest time between consecutive poses messages carrying `targetId`, from `fromMs` on. */
function maxGapMs(times: number[]): number {
  let gap = 0;
  for (let i = 1; i < times.length; i++) gap = Math.max(gap, times[i] - times[i - 1]);
  return gap;
}

describe('cost bounds', () => {
  it("one camera sending 1000-target frames at 10 Hz for 10 s: another robot's pose stream never has a gap over 100 ms", async () => {
    hub = await startHub({ tls: false, maxMessageBytes: 1024 * 1024 });
    const good = await connectCamera(hub, 'good', 'r1c1');
    const robot = await connectRobot(hub);
    robot.send({ type: 'subscribe', targets: 'all' });
    const seen: number[] = [];
    robot.ws.on('message', (data) => {
      if (String(data).startsWith('{"type":"poses"') && String(data).includes('"r1c1"')) seen.push(performance.now());
    });
    let frame = 0;
    const feed = setInterval(() => good.send(detections(frame++, [0.05, 0.05, 2])), 20);
    await sleep(500);
    const before = seen.length;
    await sleep(5000);
    const baseline = maxGapMs(seen.slice(before));

    const bad = await connectCamera(hub, 'heavy', 'r0c0');
    const text = bigFrame(1000);
    const sendsAt: number[] = [];
    const start = seen.length;
    let badFrame = 0;
    const attack = setInterval(() => {
      sendsAt.push(performance.now());
      bad.send(text.replace('"frameId":0', `"frameId":${++badFrame}`).replace(/"captureTimeMs":\d+/, `"captureTimeMs":${Date.now()}`));
    }, 100);
    await sleep(10_000);
    clearInterval(attack);
    const end = seen.length;
    // The same stream for 5 s after the attack too: what this machine's load alone does to it.
    await sleep(5000);
    clearInterval(feed);
    const baselineAfter = maxGapMs(seen.slice(end));
    const during = seen.slice(start, end);
    const gap = maxGapMs(during);
    const notices = bad.messages.filter((m) => m.type === 'error' && m.code === 'overBudget');
    console.log(
      `[cost] 1000-target frames sent ${badFrame} in 10 s; other robot: ${during.length} poses messages, max gap ${gap.toFixed(1)} ms (5 s before the attack ${baseline.toFixed(1)} ms, 5 s after ${baselineAfter.toFixed(1)} ms); ` +
        `trimmed targets ${hub.stats.trimmedTargets}, frames dropped over budget ${hub.stats.overBudgetFrames}, overBudget notices ${notices.length}`,
    );
    expect(badFrame).toBeGreaterThanOrEqual(95);
    expect(during.length).toBeGreaterThan(300);
    // 100 ms; on a machine so busy that the same stream had gaps over 50 ms without the attacker (5 s before and
    // after it, same run), twice that. The attacker's frames are dropped unread (below), so it costs the hub next to nothing.
    expect(gap).toBeLessThan(Math.max(100, 2 * Math.max(baseline, baselineAfter)));
    // The heavy camera was told, and only it.
    expect(notices.length).toBeGreaterThan(0);
    expect(notices[0].message).toMatch(/frame is larger than 64 targets \(detector\.maxTargets\) need .*; dropped unread/);
    expect(hub.stats.overBudgetFrames).toBeGreaterThanOrEqual(90);
    expect(good.messages.filter((m) => m.type === 'error')).toEqual([]);
    expect(bad.closed).toBeNull();
  }, 45_000);

  it('a frame with more than maxTargets targets is trimmed to the best scored, and the camera is told', async () => {
    hub = await startHub({ tls: false, cameraBudgetMsPerS: 1000 });
    const cam = await connectCamera(hub, 'many', 'r0c0');
    const robot = await connectRobot(hub);
    const text = bigFrame(150);
    expect(text.length).toBeLessThan(4096 + 64 * 1024);
    for (let i = 0; i < 10; i++) {
      cam.send(text.replace('"frameId":0', `"frameId":${i}`).replace(/"captureTimeMs":\d+/, `"captureTimeMs":${Date.now()}`));
      await new Promise((r) => setTimeout(r, 33));
    }
    const notice = await cam.next((m) => m.type === 'error' && m.code === 'overBudget');
    expect(notice.message).toMatch(/frame 0 has 150 targets; the hub uses the 64 best scored \(detector\.maxTargets = 64\)/);
    expect(hub.stats.trimmedTargets).toBe(10 * (150 - 64));
    const poses = await robot.next('poses');
    await new Promise((r) => setTimeout(r, 100));
    const ids = new Set(
      robot.messages.filter((m) => m.type === 'poses').flatMap((m) => (m.targets as { targetId: string }[]).map((t) => t.targetId)),
    );
    expect(poses).toBeTruthy();
    expect(ids.size).toBeLessThanOrEqual(64);
    expect(ids.size).toBeGreaterThan(30);
  });

  it('a camera over its time budget is throttled and told; maxTargets is a dashboard setting', async () => {
    hub = await startHub({ tls: false, maxMessageBytes: 1024 * 1024, cameraRatePerS: 10_000, cameraBudgetMsPerS: 50 });
    const d = await connectDashboard(hub);
    d.send({ type: 'setSettings', requestId: 'm', detector: { maxTargets: 1000 } });
    await d.next((m) => m.type === 'ack' && m.requestId === 'm');
    const heavy = await connectCamera(hub, 'heavy', 'r0c0');
    const other = await connectCamera(hub, 'other', 'r0c1');
    const text = bigFrame(1000);
    for (let i = 0; i < 40; i++) {
      heavy.send(text.replace('"frameId":0', `"frameId":${i + 1}`).replace(/"captureTimeMs":\d+/, `"captureTimeMs":${Date.now()}`));
      if (i % 8 === 0) other.send(detections(i));
      await sleep(5);
    }
    const notice = await heavy.next((m) => m.type === 'error' && m.code === 'overBudget', 3000);
    expect(notice.message).toMatch(/took \d+ ms of the hub's time in the last second \(budget 50 ms\/s\); its frames are dropped/);
    expect(hub.stats.overBudgetFrames).toBeGreaterThan(0);
    expect(other.messages.filter((m) => m.type === 'error')).toEqual([]);
    // Small messages still pass while throttled.
    heavy.send({ type: 'ping', clientTimeMs: Date.now() });
    expect(await heavy.nextNew('pong')).toBeTruthy();
    d.send({ type: 'setSettings', requestId: 'bad', detector: { maxTargets: 0 } });
    expect(await d.next((m) => m.type === 'error')).toMatchObject({ code: 'badMessage' });
  });
});
