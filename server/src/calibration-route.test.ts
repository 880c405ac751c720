import { describe, expect, it } from 'vitest';
import { readCalibrationFile } from '@roundel/calibration';
import type { Calibration } from '@roundel/protocol';
import { calibrationFileResponse } from './calibration-route.ts';

const cal = (width: number, height: number, createdAt: string): Calibration => ({
  width,
  height,
  fx: width * 0.8,
  fy: width * 0.8,
  cx: width / 2,
  cy: height / 2,
  k1: -0.1,
  k2: 0.02,
  p1: 0,
  p2: 0,
  k3: 0,
  rms: 0.08,
  views: 14,
  createdAt,
});
const stored = { 'phone-1': { '1280x720': cal(1280, 720, '2026-12-18T04:00:00Z'), '640x480': cal(640, 480, '2026-12-17T04:00:00Z') } };
const q = (s = '') => new URLSearchParams(s);

describe('/api/calibrations/<deviceId>', () => {
  it('writes every stored resolution as JSON, and one camera per OpenCV/ROS file (the newest, or the one asked for)', () => {
    const all = calibrationFileResponse('phone-1', q(), stored);
    expect(all).toMatchObject({ status: 200, filename: 'phone-1-all.json' });
    expect(readCalibrationFile(all.body).entries.map((e) => `${e.width}x${e.height}`)).toEqual(['640x480', '1280x720']);
    const ros = calibrationFileResponse('phone-1', q('format=ros-yaml'), stored);
    expect(ros).toMatchObject({ status: 200, filename: 'phone-1-1280x720.ros.yaml' });
    expect(readCalibrationFile(ros.body)).toMatchObject({ format: 'ros-yaml', entries: [{ width: 1280, fx: 1024 }] });
    const xml = calibrationFileResponse('phone-1', q('format=opencv-xml&resolution=640x480'), stored);
    expect(readCalibrationFile(xml.body).entries[0]).toMatchObject({ width: 640, rms: 0.08, views: 14 });
  });

  it('says what is wrong', () => {
    expect(calibrationFileResponse('nobody', q(), stored)).toMatchObject({
      status: 404,
      body: 'camera nobody has no calibration on this hub\n',
    });
    expect(calibrationFileResponse('phone-1', q('format=matlab'), stored)).toMatchObject({
      status: 400,
      body: expect.stringMatching(/^format must be one of json, opencv-yaml, opencv-xml, ros-yaml, got "matlab"/),
    });
    expect(calibrationFileResponse('phone-1', q('resolution=big'), stored)).toMatchObject({
      status: 400,
      body: expect.stringMatching(/^resolution must be WIDTHxHEIGHT/),
    });
    expect(calibrationFileResponse('phone-1', q('resolution=1920x1080'), stored)).toMatchObject({
      status: 404,
      body: expect.stringContaining("no entry for the stream's 1920x1080 (it has 640x480, 1280x720); 1280x720 has the same aspect ratio"),
    });
    expect(calibrationFileResponse('%E0%A4%A', q(), stored)).toMatchObject({ status: 400 });
    expect(calibrationFileResponse('__proto__', q(), stored)).toMatchObject({ status: 404 });
  });
});
