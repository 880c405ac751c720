import { describe, expect, it } from 'vitest';
import type { CameraInfo, Pose } from '@roundel/protocol';
import { frameTransforms, sceneUpdate } from './channels.ts';

const camera = (calibration: CameraInfo['calibration']): CameraInfo => ({
  deviceId: 'p1',
  slot: 'r0c0',
  state: 'active',
  connected: true,
  calibration,
  resolution: { width: 1280, height: 720 },
  worldFromCamera: { R: [1, 0, 0, 0, -1, 0, 0, 0, -1], t: [0.5, 0.2, 2.4] },
  targetsInView: 1,
  lastSeenMs: 0,
});
const pose: Pose = {
  targetId: 't1',
  position: [0.4, 0.1, 0],
  velocity: [0, 0, 0],
  covariance: [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4],
  cameras: ['r0c0'],
  latencyMs: 20,
  timeMs: 1000,
};

const finiteEverywhere = (v: unknown): boolean =>
  typeof v === 'number'
    ? Number.isFinite(v)
    : Array.isArray(v)
      ? v.every(finiteEverywhere)
      : v && typeof v === 'object'
        ? Object.values(v).every(finiteEverywhere)
        : true;

describe('Foxglove scene and transforms', () => {
  it('draw a camera looking straight down: its footprint around the point below it, the camera frame at its position', () => {
    const scene = sceneUpdate([camera(null)], [pose], 1000) as {
      entities: { id: string; lines: { points: { x: number; y: number; z: number }[] }[] }[];
    };
    const pts = scene.entities[0].lines[0].points;
    expect(pts).toHaveLength(32);
    const cx = pts.reduce((s, p) => s + p.x, 0) / pts.length,
      cy = pts.reduce((s, p) => s + p.y, 0) / pts.length;
    expect(cx).toBeCloseTo(0.5, 1);
    expect(cy).toBeCloseTo(0.2, 1);
    expect(pts.every((p) => p.z === 0)).toBe(true);
    expect(scene.entities.map((e) => e.id)).toEqual(['camera_r0c0', 'target_t1']);
    const tf = frameTransforms([camera(null)], 1000).transforms[0];
    expect(tf).toMatchObject({ parent_frame_id: 'world', child_frame_id: 'camera_r0c0', translation: { x: 0.5, y: 0.2, z: 2.4 } });
    // R = diag(1, -1, -1) is a half turn about x.
    expect(Math.abs(tf.rotation.x)).toBeCloseTo(1, 9);
  });

  it('never sends a non-finite number, even for a lens whose border has no preimage', () => {
    // Strong barrel distortion: 16 of the 32 border samples have no undistorted ray.
    const wild = {
      width: 1280,
      height: 720,
      fx: 300,
      fy: 300,
      cx: 640,
      cy: 360,
      k1: -0.5,
      k2: 0,
      p1: 0,
      p2: 0,
      k3: 0,
      rms: 1,
      views: 3,
      createdAt: '2026-12-18T00:00:00Z',
    };
    const scene = sceneUpdate([camera(wild)], [pose], 1000) as { entities: { lines: { points: unknown[] }[] }[] };
    expect(scene.entities[0].lines[0].points).toHaveLength(16);
    expect(finiteEverywhere(scene)).toBe(true);
    expect(JSON.stringify(scene)).not.toContain('null');
  });
});
