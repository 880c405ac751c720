import { describe, expect, test } from 'vitest';
import { exportCalibrationFile, importCalibrationText } from './calibration-file.ts';

const cam = { width: 1280, height: 720, fx: 1000, fy: 1001, cx: 640, cy: 360, k1: -0.1, k2: 0.05, p1: 0.001, p2: -0.001, k3: 0 };
const NOW = '2026-12-18T05:00:00.000Z';

describe('camera page calibration import/export', () => {
  test('picks the entry of the stream resolution from a calibrate-CLI list', () => {
    const text = JSON.stringify([
      { ...cam, width: 640, height: 480, cx: 320, cy: 240, rms: 0.05, views: [{ image: 'a', errorPx: 0.04 }] },
      {
        ...cam,
        rms: 0.06,
        views: [
          { image: 'b', errorPx: 0.05 },
          { image: 'c', errorPx: 0.07 },
        ],
      },
    ]);
    const r = importCalibrationText(text, { width: 1280, height: 720 }, NOW);
    expect(r).toEqual({ ok: true, format: 'json', rmsKnown: true, calibration: { ...cam, rms: 0.06, views: 2, createdAt: NOW } });
    expect(importCalibrationText(text, null, NOW)).toEqual({
      ok: false,
      message: 'calibration: the file holds 2 calibrations (640x480, 1280x720); pass the resolution to pick one',
    });
  });

  test('says what the hub would refuse, and what the file gets wrong', () => {
    expect(importCalibrationText(JSON.stringify({ ...cam, width: 12, height: 10, cx: 6, cy: 5 }), null, NOW)).toMatchObject({
      ok: false,
      message: expect.stringMatching(/^width: Too small/),
    });
    expect(importCalibrationText('image_width: 1280\ncamera_name: lab\n', { width: 1280, height: 720 }, NOW)).toMatchObject({
      ok: false,
      message: 'ROS camera_info.image_height: missing',
    });
  });

  test('exports each format under its own file name, and the export imports back', () => {
    const c = { ...cam, rms: 0.06, views: 2, createdAt: NOW };
    for (const format of ['json', 'opencv-yaml', 'opencv-xml', 'ros-yaml'] as const) {
      const f = exportCalibrationFile(c, format);
      expect(f.name).toMatch(/^roundel-calibration-1280x720\.(json|opencv\.yaml|opencv\.xml|ros\.yaml)$/);
      const back = importCalibrationText(f.text, { width: 1280, height: 720 }, '2030-01-01T00:00:00.000Z');
      expect(back.ok && back.calibration.fx).toBe(1000);
      expect(back.ok && back.format).toBe(format);
    }
  });
});
