// Hand-off scenarios: the simulator drives the Coordinator directly (no sockets).
import { describe, expect, it } from 'vitest';
import { Coordinator, CoordinatorError } from '../coord/index.ts';
import { driveCoordinator, type DriveLog, occluded, SimWorld, stillPath, switchPath, waypointsPath } from './index.ts';

const FRAME_MS = 1000 / 30;

function setup(opts: ConstructorParameters<typeof SimWorld>[0], settings?: ConstructorParameters<typeof Coordinator>[0]['settings']) {
  const world = new SimWorld(opts);
  const coord = new Coordinator({ grid: world.grid(), settings, now: () => world.timeMs });
  return { world, coord };
}

const seq = (log: DriveLog) => log.commands.map((c) => `${c.type} ${c.slot}`);

/** Largest gap between consecutive published poses of one target (hub-clock estimate times), ms. */
function maxGapMs(log: DriveLog, targetId: string): number {
  const ts = log.poses.filter((p) => p.targetId === targetId).map((p) => p.timeMs!);
  let gap = 0;
  for (let i = 1; i < ts.length; i++) gap = Math.max(gap, ts[i] - ts[i - 1]);
  return gap;
}

function errorsM(world: SimWorld, log: DriveLog, targetId: string, index: number): number[] {
  return log.poses
    .filter((p) => p.targetId === targetId)
    .map((p) => {
      const t = world.truth(p.timeMs!)[index]!;
      return Math.hypot(p.position[0] - t[0], p.position[1] - t[1]);
    });
}

const median = (xs: number[]) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

describe('hand-off (thesis chapter 5/6 scenarios)', () => {
  it('a target crossing two cameras and back gives exactly the expected resume/pause commands and one continuous track', () => {
    // r0c0 centre → r0c1 centre → r0c0 centre at 0.5 m/s, starting after 1 s.
    const { world, coord } = setup({
      rows: 1,
      cols: 2,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [2.2, 0],
              [0, 0],
            ],
            0.5,
            1,
          ),
        },
      ],
    });
    const log = driveCoordinator(world, coord, { frames: 30 * 11 });
    expect(seq(log)).toEqual(['pause r0c1', 'resume r0c1', 'pause r0c0', 'resume r0c0', 'pause r0c1']);
    expect(log.commands[1].reason).toMatch(/t1 approaching the right edge of r0c0/);
    expect(log.commands[3].reason).toMatch(/t1 approaching the left edge of r0c1/);
    expect(new Set(log.poses.map((p) => p.targetId))).toEqual(new Set(['t1']));
    expect(maxGapMs(log, 't1')).toBeLessThanOrEqual(2 * FRAME_MS + 1);
    // Published from frame 3 (confirmation) to the end, i.e. ~30 poses per second.
    expect(log.poses.length).toBeGreaterThan(30 * 10.5);
    const err = errorsM(world, log, 't1', 0);
    expect(median(err)).toBeLessThan(0.003);
    expect(Math.max(...err)).toBeLessThan(0.03);
    // While both cameras ran, simultaneous views were fused.
    expect(log.poses.some((p) => p.cameras.length === 2)).toBe(true);
    expect(log.minActive).toBeGreaterThanOrEqual(1);
    // Every decision is an event.
    expect(log.events.filter((e) => e.kind === 'pause' || e.kind === 'resume').map((e) => `${e.kind} ${e.slot}`)).toEqual(seq(log));
  });

  it('never pauses the last active camera, even when the target leaves the grid where there is no neighbour', () => {
    // Leaves r0c0 through its left edge (no camera there) and never comes back.
    const { world, coord } = setup({
      rows: 1,
      cols: 2,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [-2, 0],
            ],
            0.8,
            1,
          ),
        },
      ],
    });
    const log = driveCoordinator(world, coord, { frames: 30 * 6 });
    expect(log.commands.filter((c) => c.slot === 'r0c0' && c.type === 'pause')).toEqual([]);
    expect(log.minActive).toBeGreaterThanOrEqual(1);
    expect(seq(log)[0]).toBe('pause r0c1');
    // Lost at the border: recovery resumes the neighbour of the last camera.
    expect(log.events.some((e) => e.kind === 'lost' && e.slot === 'r0c0')).toBe(true);
    expect(seq(log)).toContain('resume r0c1');

    // A single camera is never paused either.
    const one = setup({
      rows: 1,
      cols: 1,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [-2, 0],
            ],
            0.8,
            1,
          ),
        },
      ],
    });
    const log1 = driveCoordinator(one.world, one.coord, { frames: 30 * 4 });
    expect(log1.commands).toEqual([]);
  });

  it('resumes the neighbours at once when the camera that sees a target disconnects', () => {
    const { world, coord } = setup({ rows: 1, cols: 3, targets: [{ path: stillPath([2.2, 0]) }] });
    const log = driveCoordinator(world, coord, { frames: 30 });
    expect(seq(log).sort()).toEqual(['pause r0c0', 'pause r0c2']);
    const r = coord.removeCamera('r0c1');
    expect(r.commands.map((c) => `${c.message.type} ${c.slot}`).sort()).toEqual(['resume r0c0', 'resume r0c2']);
    expect(r.commands[0].message.reason).toBe('r0c1 disconnected with t1 in view');
    expect(r.events[0]).toMatchObject({ kind: 'leave', slot: 'r0c1', targets: ['t1'] });
  });

  it('recovers a lost target: neighbours of the last camera first, then one more ring, then pauses the rest', () => {
    // Stands under r0c1, is hidden at 2 s and reappears under r0c3 at 3 s (carried there by hand).
    const path = occluded(switchPath(stillPath([2.2, 0]), stillPath([6.6, 0]), 3), [[2, 3]]);
    const { world, coord } = setup({ rows: 1, cols: 4, targets: [{ path }] });
    const log = driveCoordinator(world, coord, { frames: 30 * 8 });
    const s = seq(log);
    expect(s.slice(0, 3).sort()).toEqual(['pause r0c0', 'pause r0c2', 'pause r0c3']);
    const lost = log.events.find((e) => e.kind === 'lost')!;
    expect(lost.slot).toBe('r0c1');
    expect(lost.timeMs - (world.startTimeMs + 2000)).toBeGreaterThanOrEqual(1000); // lostTimeoutMs
    expect(lost.timeMs - (world.startTimeMs + 2000)).toBeLessThan(1000 + 3 * FRAME_MS);
    const ring1 = log.commands.slice(3, 5);
    expect(ring1.map((c) => `${c.type} ${c.slot}`).sort()).toEqual(['resume r0c0', 'resume r0c2']);
    expect(ring1[0].reason).toMatch(/neighbour of r0c1/);
    const ring2 = log.commands[5];
    expect(`${ring2.type} ${ring2.slot}`).toBe('resume r0c3');
    expect(ring2.timeMs - lost.timeMs).toBeGreaterThanOrEqual(2000 - FRAME_MS); // recoverWidenMs
    expect(ring2.timeMs - lost.timeMs).toBeLessThan(2000 + 2 * FRAME_MS);
    const recovered = log.events.find((e) => e.kind === 'recovered')!;
    expect(recovered).toBeDefined();
    expect(recovered.slot).toBe('r0c3');
    expect(recovered.targets).toEqual(['t1']);
    expect(
      log.commands
        .slice(6)
        .map((c) => `${c.type} ${c.slot}`)
        .sort(),
    ).toEqual(['pause r0c0', 'pause r0c1', 'pause r0c2']);
    // Same track id after recovery, positions at the new place.
    const last = log.poses[log.poses.length - 1];
    expect(last.targetId).toBe('t1');
    expect(Math.hypot(last.position[0] - 6.6, last.position[1])).toBeLessThan(0.01);
    expect(log.minActive).toBeGreaterThanOrEqual(1);
  });

  it('two targets crossing different edges at once resume both neighbours and pause the middle camera only when both left', () => {
    const { world, coord } = setup({
      rows: 1,
      cols: 3,
      targets: [
        {
          path: waypointsPath(
            [
              [2.2, 0.3],
              [0, 0.3],
            ],
            0.5,
            1,
          ),
        },
        {
          path: waypointsPath(
            [
              [2.2, -0.3],
              [4.4, -0.3],
            ],
            0.5,
            1,
          ),
        },
      ],
    });
    const log = driveCoordinator(world, coord, { frames: 30 * 7 });
    const s = seq(log);
    expect(s.slice(0, 2).sort()).toEqual(['pause r0c0', 'pause r0c2']);
    expect(s.slice(2, 4).sort()).toEqual(['resume r0c0', 'resume r0c2']);
    expect(s.slice(4)).toEqual(['pause r0c1']);
    // The middle camera paused only once neither target was in its footprint (2.56 m wide around x = 2.2).
    const pauseMs = log.commands[4].timeMs;
    for (const p of world.truth(pauseMs - 14.5 * FRAME_MS)) expect(Math.abs(p![0] - 2.2)).toBeGreaterThan(1.28 - 0.07);
    expect(new Set(log.poses.map((p) => p.targetId))).toEqual(new Set(['t1', 't2']));
    expect(maxGapMs(log, 't1')).toBeLessThanOrEqual(2 * FRAME_MS + 1);
    expect(maxGapMs(log, 't2')).toBeLessThanOrEqual(2 * FRAME_MS + 1);
    // Which track is which: t1 went left, t2 right.
    const end = new Map(log.poses.map((p) => [p.targetId, p.position]));
    expect(Math.min(...[...end.values()].map((p) => p[0]))).toBeLessThan(0.1);
    expect(Math.max(...[...end.values()].map((p) => p[0]))).toBeGreaterThan(4.3);
  });

  it('resumes through a corner with the 8-neighbourhood', () => {
    const { world, coord } = setup(
      {
        rows: 2,
        cols: 2,
        targets: [
          {
            path: waypointsPath(
              [
                [0, 0],
                [2.2, -1.6],
              ],
              0.5,
              1,
            ),
          },
        ],
      },
      { handoff: { neighbourhood: 8 } },
    );
    const log = driveCoordinator(world, coord, { frames: 30 * 8 });
    expect(log.commands.some((c) => c.type === 'resume' && c.slot === 'r1c1' && /corner/.test(c.reason))).toBe(true);
    expect(maxGapMs(log, 't1')).toBeLessThanOrEqual(2 * FRAME_MS + 1);
    expect(log.commands[log.commands.length - 1]).toMatchObject({ type: 'pause' });
    expect(coord.cameraStates().find((c) => c.slot === 'r1c1')!.state).toBe('active');
  });

  it('hands off in pixels for uncalibrated cameras (no positionCam, no model): same commands, no poses', () => {
    const { world, coord } = setup({
      rows: 1,
      cols: 2,
      uncalibrated: true,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [2.2, 0],
              [0, 0],
            ],
            0.5,
            1,
          ),
        },
      ],
    });
    // No camera model given either.
    for (const c of world.cameras) coord.addCamera(c.slotId);
    const log = driveCoordinator(world, coord, { frames: 30 * 11, addCameras: false });
    expect(seq(log)).toEqual(['pause r0c1', 'resume r0c1', 'pause r0c0', 'resume r0c0', 'pause r0c1']);
    expect(log.commands[1].reason).toMatch(/a target \(pixels only\) approaching the right edge of r0c0/);
    expect(log.poses).toEqual([]);
    expect(coord.tracks()).toEqual([]);
    expect(log.minActive).toBeGreaterThanOrEqual(1);
  });

  it('applies settings changed at run time and rejects bad ones with a clear error', () => {
    const { world, coord } = setup({
      rows: 1,
      cols: 2,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [2.2, 0],
            ],
            0.5,
            1,
          ),
        },
      ],
    });
    const log = driveCoordinator(world, coord, {
      frames: 30 * 6,
      onFrame: (f) => {
        if (f === 1) coord.setSettings({ handoff: { edgeThreshold: 0.3, pauseAfterMisses: 5 } });
      },
    });
    expect(seq(log).slice(0, 3)).toEqual(['pause r0c1', 'resume r0c1', 'pause r0c0']);
    // pauseAfterMisses 5: the first pause comes 5 frames after start-up, not 15.
    expect(log.commands[0].frame).toBeLessThanOrEqual(6);
    // edgeThreshold 0.3 of 640 px = 192 px instead of 96 px.
    const px = Number(/\(([\d.]+) px < 192.0 px\)/.exec(log.commands[1].reason)![1]);
    expect(px).toBeLessThan(192);
    expect(px).toBeGreaterThan(170);

    expect(() => coord.setSettings({ handoff: { edgeThreshold: 2 } })).toThrow(CoordinatorError);
    expect(() => coord.setSettings({ handoff: { edgeThreshold: 2 } })).toThrow(
      'settings.handoff.edgeThreshold must be a number in [0, 0.5], got 2',
    );
    expect(() => coord.setSettings({ handoff: { approachFrames: 1.5 } })).toThrow(/approachFrames must be an integer/);
    expect(() => coord.setSettings({ fusion: { nope: 1 } as never })).toThrow(/settings.fusion.nope is not a setting/);
    expect(coord.settings.handoff.edgeThreshold).toBe(0.3);
  });
});
