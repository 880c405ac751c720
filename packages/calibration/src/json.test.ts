import { describe, expect, it } from 'vitest';
import { calibrationToJSON, parseCalibrationJSON, type CalibrationFile } from './index.ts';

const file: CalibrationFile = {
  width: 1280,
  height: 720,
  fx: 1000.5,
  fy: 1001.25,
  cx: 640.1,
  cy: 360.2,
  k1: -0.1,
  k2: 0.05,
  p1: 0.001,
  p2: -0.0005,
  k3: 0.01,
  rms: 0.05,
  views: [{ image: 'a.png', errorPx: 0.04 }],
  rejected: [{ image: 'b.png', reason: 'hold still — the image is blurred' }],
};

describe('calibration JSON', () => {
  it('writes the keys in the documented order and round-trips', () => {
    const text = calibrationToJSON(file);
    expect(Object.keys(JSON.parse(text))).toEqual([
      'width',
      'height',
      'fx',
      'fy',
      'cx',
      'cy',
      'k1',
      'k2',
      'p1',
      'p2',
      'k3',
      'rms',
      'views',
      'rejected',
    ]);
    expect(parseCalibrationJSON(text)).toEqual(file);
  });

  it('picks the entry of a resolution from a list', () => {
    const text = calibrationToJSON([file, { ...file, width: 640, height: 480, cx: 320, cy: 240 }]);
    expect(parseCalibrationJSON(text, { width: 640, height: 480 }).cx).toBe(320);
    expect(() => parseCalibrationJSON(text)).toThrow(/holds 2 calibrations \(1280x720, 640x480\)/);
    expect(() => parseCalibrationJSON(text, { width: 1920, height: 1080 })).toThrow(/no entry for the stream's 1920x1080/);
  });

  it('names the bad field', () => {
    const bad = (patch: Record<string, unknown>) => () => parseCalibrationJSON(JSON.stringify({ ...file, ...patch }));
    expect(bad({ fx: -3 })).toThrow(/calibration\.fx: expected a positive focal length/);
    expect(bad({ k2: 'x' })).toThrow(/calibration\.k2: expected a finite number, got "x"/);
    expect(bad({ width: 12.5 })).toThrow(/calibration\.width: expected an integer/);
    expect(bad({ cx: 5000 })).toThrow(/calibration\.cx: expected a principal point inside the image/);
    expect(bad({ views: [{ image: 3 }] })).toThrow(/calibration\.views\[0\]/);
    expect(() => parseCalibrationJSON('{oops')).toThrow(/not valid JSON/);
    expect(() => parseCalibrationJSON(JSON.stringify([{ ...file }, { ...file, p1: null }]))).toThrow(/calibration\[1\]\.p1/);
  });
});
