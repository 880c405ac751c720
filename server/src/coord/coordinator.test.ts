import { computeEdgeDistances, type DetectedTarget, type Detections } from '@roundel/protocol';
import { describe, expect, it } from 'vitest';
import { buildSlots, ClockSync, Coordinator, CoordinatorError, createCoordinator, toHandoffEvent, transformPoint } from './index.ts';
import { initState, predict, update } from './kalman.ts';
import { DEFAULT_COORDINATOR_SETTINGS } from './settings.ts';

const W = 640,
  H = 480;

function target(
  positionCam: [number, number, number],
  stdM: [number, number, number] = [0.001, 0.001, 0.01],
  extra: Partial<DetectedTarget> = {},
): DetectedTarget {
  const u = (500 * positionCam[0]) / positionCam[2] + 319.5,
    v = (500 * positionCam[1]) / positionCam[2] + 239.5;
  return {
    ellipse: { cx: u, cy: v, a: 15, b: 15, angle: 0 },
    u,
    v,
    positionCam,
    normalCam: [0, 0, -1],
    stdM,
    edgeDistances: computeEdgeDistances({ cx: u, cy: v, a: 15, b: 15, angle: 0 }, W, H),
    score: 0.9,
    ...extra,
  };
}

function dets(frameId: number, captureTimeMs: number, targets: DetectedTarget[]): Detections {
  return { type: 'detections', frameId, captureTimeMs, frameWidth: W, frameHeight: H, processingMs: 5, targets };
}

const grid = { rows: 1, cols: 2, spacingM: [2, 2] as [number, number], cameraHeightM: 2 };

describe('world mapping', () => {
  it('maps camera-frame positions of a downward camera in slot r0c1 into the origin camera floor frame', () => {
    const slots = buildSlots({ rows: 2, cols: 2, spacingM: [2.2, 1.6], cameraHeightM: 2 });
    const s = slots.get('r1c1')!;
    // x right = world x, y down = world −y, z forward = world −z.
    transformPoint(s.worldFromCamera, [0.1, 0.2, 2]).forEach((v, i) => expect(v).toBeCloseTo([2.3, -1.8, 0][i], 12));
    expect(s.edgeNeighbours).toEqual({ left: 'r1c0', top: 'r0c1' });
    expect(s.cornerNeighbours).toEqual({ 'top+left': 'r0c0' });
    expect(buildSlots({ rows: 1, cols: 3, spacingM: [1, 1], offsetsM: { r0c2: [2.5, 0.1] } }).get('r0c2')!.worldFromCamera.t).toEqual([
      2.5, 0.1, 2,
    ]);
  });

  it('applies the world frame transform and explicit registrations', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.setWorldFrame({ source: 'manual', originSlot: 'r0c0', transform: { theta: Math.PI / 2, tx: 1, ty: 0 } });
    const p = transformPoint(c.slotPose('r0c1')!, [0, 0, 2]);
    expect(p[0]).toBeCloseTo(1, 9);
    expect(p[1]).toBeCloseTo(2, 9);
    c.setSlotPose('r0c1', { R: [1, 0, 0, 0, -1, 0, 0, 0, -1], t: [5, 5, 3] });
    expect(c.slotPose('r0c1')!.t).toEqual([5, 5, 3]);
    expect(() => c.setSlotPose('r0c1', { R: [2, 0, 0, 0, 1, 0, 0, 0, 1], t: [0, 0, 0] })).toThrow(/orthonormal/);
    expect(() => c.setSlotPose('r5c5', null)).toThrow(/slot r5c5 is not in the 1 × 2 grid/);
  });

  it('rejects bad grids with the field named', () => {
    expect(() => new Coordinator({ grid: { rows: 0, cols: 2, spacingM: [1, 1] } })).toThrow(
      'grid.rows must be an integer in [1, 32], got 0',
    );
    expect(() => new Coordinator({ grid: { rows: 1, cols: 2 } as never })).toThrow(/grid.offsetsM.r0c0 is missing/);
    expect(() => new Coordinator({ grid: { rows: 1, cols: 2, spacingM: [1, 1], offsetsM: { r3c0: [0, 0] } } })).toThrow(
      /offsetsM key "r3c0"/,
    );
  });
});

describe('fusion and tracking', () => {
  it('confirms a track after confirmHits frames, names it t1 and publishes world position, velocity and covariance', () => {
    let now = 0;
    const c = new Coordinator({ grid, now: () => now });
    c.addCamera('r0c0');
    const out = [];
    for (let i = 0; i < 30; i++) {
      const t = 1000 + i * 33.3;
      const x = 0.3 * (i * 0.0333); // 0.3 m/s along world x
      out.push(c.onDetections('r0c0', dets(i, t, [target([x, -0.1, 2])]), t + 6));
    }
    expect(out[0].poses).toEqual([]);
    expect(out[1].poses).toEqual([]);
    expect(out[2].poses[0].targetId).toBe('t1');
    const last = out[29].poses[0];
    expect(last.position[0]).toBeCloseTo(0.3 * 29 * 0.0333, 2);
    expect(last.position[1]).toBeCloseTo(0.1, 6);
    expect(last.position[2]).toBeCloseTo(0, 1);
    expect(last.velocity[0]).toBeCloseTo(0.3, 1);
    expect(last.covariance).toHaveLength(9);
    expect(last.covariance[0]).toBeLessThan(1e-6);
    expect(last.cameras).toEqual(['r0c0']);
    now = 0;
  });

  it('fuses simultaneous views from two cameras by inverse variance', () => {
    const c = new Coordinator({ grid, settings: { tracking: { confirmHits: 1 } }, now: () => 0 });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    // World point (1.0, 0, 0): camera A sees x = +1.0, camera B sees x = −1.0; B is 4× less noisy along x... and biased.
    c.onDetections('r0c0', dets(0, 1000, [target([1.0, 0, 2], [0.02, 0.02, 0.02])]), 1005);
    const r = c.onDetections('r0c1', dets(0, 1005, [target([-1.0 + 0.01, 0, 2], [0.01, 0.01, 0.02])]), 1010);
    const p = r.poses[0];
    expect(p.cameras.sort()).toEqual(['r0c0', 'r0c1']);
    // Inverse-variance mean of 1.00 (var 4e-4) and 1.01 (var 1e-4) = 1.008, variance 8e-5.
    expect(p.position[0]).toBeCloseTo(1.008, 4);
    expect(p.covariance[0]).toBeCloseTo(8e-5, 6);
    expect(c.tracks()).toHaveLength(1);
  });

  it('keeps two targets apart (t1, t2), uses marker ids as track ids, drops tentative and dead tracks', () => {
    let now = 0;
    const c = new Coordinator({ grid, now: () => now });
    c.addCamera('r0c0');
    for (let i = 0; i < 5; i++) {
      const t = 1000 + i * 33;
      c.onDetections('r0c0', dets(i, t, [target([0, 0, 2]), target([0.5, 0, 2]), target([-0.5, 0.2, 2], undefined, { id: 7 })]), t + 5);
    }
    expect(
      c
        .tracks()
        .map((t) => t.targetId)
        .sort(),
    ).toEqual(['m7', 't1', 't2']);
    // A one-frame blip stays tentative and disappears.
    c.onDetections('r0c0', dets(5, 1200, [target([0.9, 0.3, 2])]), 1205);
    expect(c.tracks().filter((t) => !t.confirmed)).toHaveLength(1);
    c.tick(1205 + 301);
    expect(c.tracks().filter((t) => !t.confirmed)).toHaveLength(0);
    // Lost after lostTimeoutMs, dropped after dropTrackAfterMs.
    const lost = c.tick(1140 + 1001);
    expect(
      lost.events
        .filter((e) => e.kind === 'lost')
        .map((e) => e.targets[0])
        .sort(),
    ).toEqual(['m7', 't1', 't2']);
    expect(c.tracks().every((t) => t.lost)).toBe(true);
    c.tick(1140 + 5001);
    expect(c.tracks()).toEqual([]);
    now = 0;
  });

  it('maps a detection without positionCam through the camera model to the floor', () => {
    const c = new Coordinator({ grid, settings: { tracking: { confirmHits: 1 } }, now: () => 0 });
    c.addCamera('r0c1', { width: W, height: H, fx: 500, fy: 500, cx: 319.5, cy: 239.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0 });
    const t = target([0.4, -0.2, 2]);
    const r = c.onDetections('r0c1', dets(0, 1000, [{ ...t, positionCam: null, stdM: null }]), 1005);
    expect(r.poses[0].position[0]).toBeCloseTo(2.4, 9);
    expect(r.poses[0].position[1]).toBeCloseTo(0.2, 9);
    expect(r.poses[0].position[2]).toBeCloseTo(0, 9);
    // defaultStdM 0.01 → variance 1e-4.
    expect(r.poses[0].covariance[0]).toBeCloseTo(1e-4, 9);
  });

  it('reports latency from capture using the camera clock offset (ping samples)', () => {
    const c = new Coordinator({ grid, settings: { tracking: { confirmHits: 1 } }, now: () => 0 });
    c.addCamera('r0c0');
    // Camera clock is hub − 50 000 ms; round trips of 8, 2 and 6 ms (asymmetric).
    c.addClockSample('r0c0', { clientSendMs: 0, serverReceiveMs: 50_006, serverSendMs: 50_006, clientReceiveMs: 8 });
    c.addClockSample('r0c0', { clientSendMs: 100, serverReceiveMs: 50_101, serverSendMs: 50_101, clientReceiveMs: 102 });
    c.addClockSample('r0c0', { clientSendMs: 200, serverReceiveMs: 50_201, serverSendMs: 50_202, clientReceiveMs: 207 });
    expect(c.clockOf('r0c0').offsetMs).toBe(50_000);
    const r = c.onDetections('r0c0', dets(0, 1000, [target([0, 0, 2])]), 51_012);
    expect(r.poses[0].latencyMs).toBeCloseTo(12, 9);
    expect(r.poses[0].timeMs).toBeCloseTo(51_000, 9);
  });
});

describe('ClockSync', () => {
  it('takes the offset of the minimum-RTT sample in a sliding window', () => {
    const cs = new ClockSync({ windowSize: 3 });
    expect(cs.offsetMs).toBe(0);
    cs.addSample({ clientSendMs: 0, serverReceiveMs: 1003, serverSendMs: 1003, clientReceiveMs: 4 }); // rtt 4, offset 1001
    cs.addSample({ clientSendMs: 10, serverReceiveMs: 1020, serverSendMs: 1021, clientReceiveMs: 31 }); // rtt 20
    expect(cs.offsetMs).toBe(1001);
    expect(cs.rttMs).toBe(4);
    cs.addSample({ clientSendMs: 40, serverReceiveMs: 1045, serverSendMs: 1045, clientReceiveMs: 50 }); // rtt 10, offset 1000
    cs.addSample({ clientSendMs: 60, serverReceiveMs: 1075, serverSendMs: 1075, clientReceiveMs: 80 }); // pushes the rtt-4 sample out
    expect(cs.rttMs).toBe(10);
    expect(cs.offsetMs).toBe(1000);
    expect(cs.toHubTime(5)).toBe(1005);
    expect(() => cs.addSample({ clientSendMs: 10, serverReceiveMs: 0, serverSendMs: 0, clientReceiveMs: 5 })).toThrow(
      /negative round trip/,
    );
    expect(() => new ClockSync({ windowSize: 0 })).toThrow(/windowSize must be an integer/);
  });

  it('keeps a quick exchange over slower later ones until its drift bound has grown past theirs', () => {
    const cs = new ClockSync();
    // a burst on joining: round trips 2-6 ms, the quickest (2 ms) says 1000
    for (const [t, rtt, off] of [
      [0, 6, 1002],
      [250, 2, 1000],
      [500, 4, 1001],
    ])
      cs.addSample({ clientSendMs: t, serverReceiveMs: t + off + rtt / 2, serverSendMs: t + off + rtt / 2, clientReceiveMs: t + rtt });
    expect(cs.offsetMs).toBe(1000);
    // 10 s later a busy exchange (40 ms round trip, reading 1015): the quick one still wins
    cs.addSample({ clientSendMs: 10_000, serverReceiveMs: 11_035, serverSendMs: 11_035, clientReceiveMs: 10_040 });
    expect(cs.offsetMs).toBe(1000);
    // 100 s after the burst its bound is 1 + 5 ms: a fresh 8 ms exchange (bound 4 ms) takes over
    cs.addSample({ clientSendMs: 100_000, serverReceiveMs: 101_004, serverSendMs: 101_004, clientReceiveMs: 100_008 });
    expect(cs.offsetMs).toBe(1000);
    expect(cs.rttMs).toBe(8);
  });

  it('bounds the offset by the smallest one-way delay when only camera send times are known', () => {
    const cs = new ClockSync();
    cs.addOneWay(100, 5_107);
    cs.addOneWay(200, 5_203);
    cs.addOneWay(300, 5_310);
    expect(cs.offsetMs).toBe(5_003);
  });
});

describe('Kalman filter', () => {
  it('converges to a constant velocity and shrinks the covariance', () => {
    let s = initState(0, [0, 0, 0], [1e-4, 1e-4, 1e-4]);
    for (let i = 1; i <= 60; i++) {
      s = update(predict(s, i * 33.3, 0.1), [0.5 * i * 0.0333, -0.2 * i * 0.0333, 0], [1e-6, 1e-6, 1e-6]);
    }
    expect(s.velocity[0]).toBeCloseTo(0.5, 2);
    expect(s.velocity[1]).toBeCloseTo(-0.2, 2);
    expect(s.cov[0][0]).toBeLessThan(1e-6);
    const p = predict(s, 60 * 33.3 + 1000, 0.1);
    expect(p.position[0]).toBeCloseTo(s.position[0] + 0.5, 2);
    expect(p.cov[0][0]).toBeGreaterThan(s.cov[0][0]);
  });
});

describe('cameras and errors', () => {
  it('names unknown cameras, unknown slots and bad settings with codes the transport maps to error codes', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    expect(() => c.onDetections('nope', dets(0, 0, []), 0)).toThrow(CoordinatorError);
    try {
      c.onDetections('nope', dets(0, 0, []), 0);
    } catch (e) {
      expect((e as CoordinatorError).code).toBe('unknownCamera');
    }
    c.addCamera('r0c0');
    // cameras are named by slot: the hub decides who holds one (slots.ts, slotTaken); a second join is a reconnect
    expect(c.addCamera('r0c0').events[0]).toMatchObject({ kind: 'join', slot: 'r0c0', reason: 'reconnected in r0c0' });
    try {
      c.addCamera('r9c0');
      expect.unreachable();
    } catch (e) {
      expect((e as CoordinatorError).code).toBe('unknownSlot');
    }
    expect(() => new Coordinator({ grid, settings: { tracking: { confirmHits: 0 } } })).toThrow(
      'settings.tracking.confirmHits must be an integer in [1, 1000], got 0',
    );
    expect(() => c.setSettings({ handoff: { neighbourhood: 6 as 4 } })).toThrow(
      'settings.handoff.neighbourhood must be one of 4, 8, got 6',
    );
    expect(c.settings).toEqual(DEFAULT_COORDINATOR_SETTINGS);
  });

  it('marks a silent camera offline, which then no longer counts as active, and back online on its next message', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    c.onStatus('r0c1', { type: 'status', state: 'active', fps: 30, msPerFrame: 5, resolution: { width: W, height: H } }, 4000);
    expect(c.activeCount()).toBe(2);
    const r = c.tick(5001);
    expect(r.events.map((e) => [e.kind, e.slot])).toEqual([['leave', 'r0c0']]);
    expect(c.activeCount()).toBe(1);
    expect(c.cameraStates().find((s) => s.slot === 'r0c0')!.state).toBe('offline');
    const back = c.onDetections('r0c0', dets(1, 5000, []), 5100);
    expect(back.events[0]).toMatchObject({ kind: 'join', reason: 'back online' });
    expect(toHandoffEvent(back.events[0])).toEqual({ timeMs: 5100, kind: 'join', camera: 'r0c0', reason: 'back online' });
  });

  it('exposes the CoordinatorPort shape the transport uses (cameras named by slot)', () => {
    const port = createCoordinator({
      grid,
      registrations: {},
      now: () => 0,
      settings: {
        detector: {} as never,
        handoff: { ...DEFAULT_COORDINATOR_SETTINGS.handoff, pauseAfterMisses: 2 },
        fusion: { ...DEFAULT_COORDINATOR_SETTINGS.fusion },
      },
    });
    expect(port.onCameraJoin('r0c0', { deviceId: 'phone-1', calibration: null }, 0).events[0]).toMatchObject({
      kind: 'join',
      camera: 'r0c0',
    });
    port.onCameraJoin('r0c1', { deviceId: 'phone-2', calibration: null }, 0);
    const cmds = [];
    for (let i = 0; i < 6; i++) {
      port.onDetections('r0c0', dets(i, 1000 + i * 33, [target([0, 0, 2])]), 1005 + i * 33);
      cmds.push(...port.onDetections('r0c1', dets(i, 1000 + i * 33, []), 1006 + i * 33).commands);
    }
    // Start-up search: no pause before t1 is confirmed (third frame), then at once.
    expect(cmds).toEqual([{ cameraId: 'r0c1', message: { type: 'pause', reason: 'no target for 3 frames' } }]);
  });
});

describe('ClockSync one-way window', () => {
  it('forgets the smallest delay once it leaves the window', () => {
    const cs = new ClockSync({ oneWayWindowSize: 3 });
    cs.addOneWay(0, 10); // 10
    cs.addOneWay(0, 12);
    cs.addOneWay(0, 11);
    expect(cs.offsetMs).toBe(10);
    cs.addOneWay(0, 15); // 10 leaves
    expect(cs.offsetMs).toBe(11);
    cs.addOneWay(0, 9);
    expect(cs.offsetMs).toBe(9);
  });
});

describe('pipeline stages', () => {
  it('hands off on the edge distances the phone sends (the ellipse extent), not on the centre', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    expect(
      c.onStatus('r0c1', { type: 'status', state: 'paused', fps: 0, msPerFrame: 0, resolution: { width: W, height: H } }, 10).events[0],
    ).toMatchObject({ kind: 'pause', slot: 'r0c1' });
    const cmds = [];
    // the centre stays 240 px from the right edge (beyond 0.15 × 640 = 96 px); the reported extent approaches it
    for (const [i, right] of [120, 110, 100, 90].entries()) {
      const t = target([0, 0, 2]);
      cmds.push(
        ...c.onDetections('r0c0', dets(i, 1000 + i * 33, [{ ...t, edgeDistances: { ...t.edgeDistances, right } }]), 1005 + i * 33).commands,
      );
    }
    expect(cmds).toEqual([
      { slot: 'r0c1', message: { type: 'resume', reason: 't1 approaching the right edge of r0c0 (90.0 px < 96.0 px)' } },
    ]);
  });

  it('holdAllCameras keeps every camera running; released, the hand-off policy pauses again', () => {
    const c = new Coordinator({ grid, now: () => 0, settings: { handoff: { pauseAfterMisses: 2 } } });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    const frames = (from: number, n: number) => {
      const cmds = [];
      for (let i = from; i < from + n; i++) {
        c.onDetections('r0c0', dets(i, 1000 + i * 33, [target([0, 0, 2])]), 1005 + i * 33);
        cmds.push(...c.onDetections('r0c1', dets(i, 1000 + i * 33, []), 1006 + i * 33).commands);
      }
      return cmds;
    };
    c.holdAllCameras(true);
    expect(frames(0, 10)).toEqual([]);
    expect(c.cameraStates().map((s) => s.commanded)).toEqual(['active', 'active']);
    c.holdAllCameras(false);
    expect(frames(10, 1)).toEqual([{ slot: 'r0c1', message: { type: 'pause', reason: 'no target for 11 frames' } }]);
  });

  it('shows the frame stage every frame with the capture time association uses (camera clock → hub clock)', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    const seen: [string, number, number][] = [];
    c.setFrameStage({ observe: (slot, msg, captureHubMs) => seen.push([slot, msg.frameId, captureHubMs]) });
    c.addCamera('r0c0');
    c.addClockSample('r0c0', { clientSendMs: 0, serverReceiveMs: 50_006, serverSendMs: 50_006, clientReceiveMs: 8 });
    c.onDetections('r0c0', dets(7, 1000, [target([0, 0, 2])]), 51_012);
    c.setFrameStage(null);
    c.onDetections('r0c0', dets(8, 1033, []), 51_045);
    expect(seen).toEqual([['r0c0', 7, 51_002]]);
  });
});
