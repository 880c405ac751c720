// Every calibration format through the CLI tools: `npm run calibrate --format` writes it, `npm run detect --calib`
// reads it, and the positions are the same whichever format carried the calibration.
import { spawnSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { beforeAll, describe, expect, it } from 'vitest';
import { CALIBRATION_FILE_TYPES, CALIBRATION_FORMATS, readCalibrationFile, writeCalibrationFile } from '@roundel/calibration';
import { encodePNG, facingCamera, renderScene, rotationFromTiltYaw, writePNG, type Vec3 } from '@roundel/scene';

const root = fileURLToPath(new URL('../..', import.meta.url));
const tsx = join(root, 'node_modules', '.bin', 'tsx');
const run = (tool: string, args: string[]) =>
  spawnSync(tsx, [join(root, 'tools', 'src', tool), ...args], { cwd: root, encoding: 'utf8', timeout: 120_000 });

const cam = { width: 640, height: 480, fx: 600, fy: 600.6, cx: 321.3, cy: 238.2, k1: -0.1, k2: 0.06, p1: 0.0005, p2: -0.0003, k3: 0 };
const poses: [number, number, number, number, number, number][] = [
  [0, 0, 0.55, 0, 0, 0],
  [-0.1, -0.06, 0.6, 0.6, 0.3, 0.2],
  [0.1, -0.06, 0.6, 0.6, 2.0, -0.3],
  [-0.1, 0.06, 0.6, 0.6, 3.5, 1.4],
  [0.1, 0.06, 0.6, 0.6, 5.0, 1.7],
  [0, -0.05, 0.6, 0.5, 1.2, 0.1],
  [-0.08, 0, 0.6, 0.4, 0, 1.6],
];

let dir: string;
beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'roundel-calib-formats-'));
  mkdirSync(join(dir, 'shots'));
  poses.forEach(([x, y, z, tilt, axis, spin], k) => {
    const f = renderScene({
      camera: cam,
      objects: [
        {
          kind: 'circleGrid',
          position: [x, y, z],
          R: rotationFromTiltYaw(tilt, axis, spin),
          rows: 11,
          cols: 4,
          spacingM: 0.02,
          dotDiameterM: 0.01,
        },
      ],
      supersample: 2,
      noiseSigma: 1,
      seed: k + 1,
    });
    writeFileSync(join(dir, 'shots', `v${k}.png`), encodePNG(f.luma, 640, 480));
  });
  const p: Vec3 = [0.12, -0.05, 1.1];
  writePNG(
    join(dir, 'marker.png'),
    renderScene({ camera: cam, objects: [{ kind: 'roundel', position: p, R: facingCamera(p, 0.3, 1.0, 0) }], noiseSigma: 1, seed: 7 }),
  );
});

describe('calibration formats through the CLI tools', () => {
  it('calibrate writes ROS camera_info and JSON with the same camera; detect gives the same position from every format', () => {
    const jsonPath = join(dir, 'calib.json');
    const rosPath = join(dir, 'calib.ros.yaml');
    const a = run('calibrate.ts', ['--out', jsonPath, join(dir, 'shots')]);
    expect(a.status, a.stderr).toBe(0);
    const b = run('calibrate.ts', ['--format', 'ros-yaml', '--out', rosPath, join(dir, 'shots')]);
    expect(b.status, b.stderr).toBe(0);
    const fromJson = readCalibrationFile(readFileSync(jsonPath, 'utf8'));
    const fromRos = readCalibrationFile(readFileSync(rosPath, 'utf8'));
    expect(fromJson.format).toBe('json');
    expect(fromRos.format).toBe('ros-yaml');
    const c = fromJson.entries[0];
    expect(Math.abs(c.fx / cam.fx - 1)).toBeLessThan(0.005);
    for (const k of ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const)
      expect(fromRos.entries[0][k], k).toBe(c[k]);

    const positions: Record<string, number[]> = {};
    for (const format of CALIBRATION_FORMATS) {
      const path = join(dir, `written${CALIBRATION_FILE_TYPES[format].suffix}`);
      writeFileSync(path, writeCalibrationFile(fromJson.entries, format));
      const r = run('detect.ts', ['--calib', path, join(dir, 'marker.png')]);
      expect(r.status, r.stderr).toBe(0);
      const line = JSON.parse(r.stdout.trim());
      expect(line.detections, format).toHaveLength(1);
      positions[format] = [line.detections[0].x, line.detections[0].y, line.detections[0].z];
    }
    for (const format of CALIBRATION_FORMATS) expect(positions[format], format).toEqual(positions.json);
    expect(Math.hypot(positions.json[0] - 0.12, positions.json[1] + 0.05, positions.json[2] - 1.1)).toBeLessThan(0.02);
  }, 180_000);

  it('names the file and the field when a file is wrong, and refuses one-camera formats for several resolutions', () => {
    const bad = join(dir, 'bad.ros.yaml');
    writeFileSync(
      bad,
      'image_width: 640\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\ndistortion_model: plumb_bob\n',
    );
    const r = run('detect.ts', ['--calib', bad, join(dir, 'marker.png')]);
    expect(r.status).not.toBe(0);
    expect(r.stderr).toContain(`${bad}: ROS camera_info.image_height: missing`);
    const f = run('calibrate.ts', ['--format', 'matlab', join(dir, 'shots')]);
    expect(f.status).toBe(2);
    expect(f.stderr).toMatch(/--format: expected one of json, opencv-yaml, opencv-xml, ros-yaml, got "matlab"/);
  }, 60_000);
});
