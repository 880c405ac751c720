import { describe, expect, it } from 'vitest';
import type { Detections, Pose } from './index.ts';
import { DEFAULT_PLAUSIBILITY, detectionsProblem, poseProblem, statusProblem } from './plausibility.ts';

const now = 1_765_544_700_000;
const frame = (): Detections => ({
  type: 'detections',
  frameId: 1,
  captureTimeMs: now - 20,
  frameWidth: 1280,
  frameHeight: 720,
  processingMs: 5,
  targets: [
    {
      ellipse: { cx: 640, cy: 360, a: 30, b: 28, angle: 0 },
      u: 640,
      v: 360,
      positionCam: [0.1, 0.1, 2],
      normalCam: [0, 0, -1],
      stdM: [0.001, 0.001, 0.004],
      edgeDistances: { left: 610, right: 610, top: 330, bottom: 330 },
      score: 0.9,
    },
  ],
});

describe('detectionsProblem', () => {
  it('passes a real frame and names the field and range of each implausible value', () => {
    expect(detectionsProblem(frame(), now, null)).toBeNull();
    const cases: [(d: Detections) => void, RegExp][] = [
      [
        (d) => {
          d.targets[0].positionCam = [0, 0, 60];
        },
        /targets\.0\.positionCam: distance 60 m is outside 0\.05–50 m/,
      ],
      [
        (d) => {
          d.targets[0].positionCam = [0, 0.1, -1];
        },
        /positionCam: z = -1 m/,
      ],
      [
        (d) => {
          d.targets[0].stdM = [0.001, 2, 0.001];
        },
        /stdM\.1: 2 m is outside 0\.000001–1 m/,
      ],
      [
        (d) => {
          d.targets[0].normalCam = [0, 0, -0.5];
        },
        /normalCam: length 0\.5/,
      ],
      [
        (d) => {
          d.targets[0].v = 720;
        },
        /u, v: \(640, 720\) is outside the 1280×720 frame/,
      ],
      [
        (d) => {
          d.captureTimeMs = now + 2 * 86_400_000;
        },
        /captureTimeMs: .* more than 86400000 ms/,
      ],
      [
        (d) => {
          d.processingMs = 20_000;
        },
        /processingMs: 20000 is outside 0–10000 ms/,
      ],
    ];
    for (const [change, says] of cases) {
      const d = frame();
      change(d);
      expect(detectionsProblem(d, now, null)).toMatch(says);
    }
  });

  it('after clock sync, uses the offset; the range is configurable', () => {
    const d = frame();
    d.captureTimeMs = now - 3_600_000;
    expect(detectionsProblem(d, now, null)).toBeNull();
    expect(detectionsProblem(d, now, 3_600_000)).toBeNull();
    expect(detectionsProblem(d, now, 0)).toMatch(/after clock sync; expected within ±5000 ms/);
    const far = frame();
    far.targets[0].positionCam = [0, 0, 60];
    expect(detectionsProblem(far, now, null, { ...DEFAULT_PLAUSIBILITY, maxRangeM: 100 })).toBeNull();
  });
});

describe('poseProblem and statusProblem', () => {
  const pose = (): Pose => ({
    targetId: 't1',
    position: [1, 2, 0],
    velocity: [0, 0, 0],
    covariance: [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4],
    cameras: ['r0c0'],
    latencyMs: 30,
    timeMs: now,
  });
  it('accepts a real pose and refuses non-finite or absurd numbers', () => {
    expect(poseProblem(pose(), now)).toBeNull();
    for (const [change, says] of [
      [
        (p: Pose) => {
          p.position[0] = NaN;
        },
        /t1\.position\.0: NaN/,
      ],
      [
        (p: Pose) => {
          p.velocity[2] = Infinity;
        },
        /velocity\.2: Infinity/,
      ],
      [
        (p: Pose) => {
          p.covariance[4] = -1;
        },
        /covariance\.4: -1 is outside 0–/,
      ],
      [
        (p: Pose) => {
          p.latencyMs = 1e308;
        },
        /latencyMs/,
      ],
      [
        (p: Pose) => {
          p.timeMs = -1e308;
        },
        /timeMs/,
      ],
    ] as const) {
      const p = pose();
      change(p);
      expect(poseProblem(p, now)).toMatch(says);
    }
    expect(statusProblem({ fps: 30, msPerFrame: 5 })).toBeNull();
    expect(statusProblem({ fps: 1e308, msPerFrame: 5 })).toMatch(/fps/);
  });
});
