import { readdirSync, readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import {
  CALIBRATION_FORMATS,
  calibrationMessageFields,
  detectCalibrationFormat,
  pickCalibration,
  readCalibrationFile,
  writeCalibrationFile,
  type CalibrationEntry,
} from './index.ts';

const cam: CalibrationEntry = {
  width: 1280,
  height: 720,
  fx: 1000.5,
  fy: 1001.25,
  cx: 640.125,
  cy: 360.2,
  k1: -0.1,
  k2: 0.05,
  p1: 0.001,
  p2: -5e-7,
  k3: 0.01,
  rms: 0.05,
  views: 12,
  createdAt: '2026-12-18T04:00:00.000Z',
};
const camera = (e: CalibrationEntry) => ({
  width: e.width,
  height: e.height,
  fx: e.fx,
  fy: e.fy,
  cx: e.cx,
  cy: e.cy,
  k1: e.k1,
  k2: e.k2,
  p1: e.p1,
  p2: e.p2,
  k3: e.k3,
});

// What OpenCV's calibration sample (samples/cpp/calibration.cpp) writes through cv::FileStorage.
const OPENCV_SAMPLE_YAML = `%YAML:1.0
---
calibration_time: "Fri Dec 18 04:53:35 2026"
nr_of_frames: 15
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 2.5000000000000001e-02
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.3591573396163199e+02, 0., 3.4228315473308373e+02, 0.,
       5.3591573396163199e+02, 2.3557082909788173e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -2.6637260909660682e-01, -3.8588898922304653e-02,
       1.7831947042852964e-03, -2.8122100441115472e-04,
       2.3839153080878486e-01 ]
avg_reprojection_error: 3.9259109564548277e-01
`;
const OPENCV_SAMPLE_XML = `<?xml version="1.0"?>
<opencv_storage>
<calibration_time>"Fri Dec 18 04:53:35 2026"</calibration_time>
<nr_of_frames>15</nr_of_frames>
<image_width>640</image_width>
<image_height>480</image_height>
<!-- a comment OpenCV ignores -->
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    5.3591573396163199e+02 0. 3.4228315473308373e+02 0.
    5.3591573396163199e+02 2.3557082909788173e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    -2.6637260909660682e-01 -3.8588898922304653e-02 1.7831947042852964e-03
    -2.8122100441115472e-04 2.3839153080878486e-01</data></distortion_coefficients>
<avg_reprojection_error>3.9259109564548277e-01</avg_reprojection_error>
</opencv_storage>
`;
// What ROS camera_calibration (camera_calibration_parsers) writes as ost.yaml.
const ROS_SAMPLE = `image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [628.87306,   0.     , 319.36543,
           0.     , 628.01283, 232.96432,
           0.     ,   0.     ,   1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.100522, -0.211524, -0.002039, 0.000406, 0.000000]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1., 0., 0.,
         0., 1., 0.,
         0., 0., 1.]
projection_matrix:
  rows: 3
  cols: 4
  data: [638.2204 ,   0.     , 319.38127,   0.     ,
           0.     , 639.70435, 231.88081,   0.     ,
           0.     ,   0.     ,   1.     ,   0.     ]
`;

describe('calibration files', () => {
  it('round-trips every format exactly (the 11 numbers, and rms/views/createdAt where the format holds them)', () => {
    for (const format of CALIBRATION_FORMATS) {
      const text = writeCalibrationFile([cam], format);
      expect(detectCalibrationFormat(text), format).toBe(format);
      const back = readCalibrationFile(text);
      expect(back.format).toBe(format);
      expect(back.entries).toHaveLength(1);
      expect(camera(back.entries[0]), format).toEqual(camera(cam));
      if (format !== 'ros-yaml') expect(back.entries[0], format).toMatchObject({ rms: cam.rms, views: 12, createdAt: cam.createdAt });
      // Writing what was read gives the same text.
      expect(writeCalibrationFile(back.entries, format), format).toBe(text);
    }
  });

  it('reads our JSON as `npm run calibrate` writes it (a list, views as a list) and the plain 11-key form', () => {
    const cli = JSON.stringify([
      {
        ...camera(cam),
        rms: 0.04,
        views: [
          { image: 'a.png', errorPx: 0.03 },
          { image: 'b.png', errorPx: 0.05 },
        ],
        rejected: [{ image: 'c.png', reason: 'blurred' }],
        std: { fx: 0.1, fy: 0.1, cx: 0.2, cy: 0.2, k1: 1e-3, k2: 1e-3, p1: 1e-5, p2: 1e-5, k3: 1e-2 },
      },
    ]);
    const r = readCalibrationFile(cli);
    expect(r.format).toBe('json');
    expect(r.entries[0].views).toHaveLength(2);
    expect(calibrationMessageFields(r.entries[0], '2026-12-18T00:00:00Z')).toEqual({
      ...camera(cam),
      rms: 0.04,
      views: 2,
      createdAt: '2026-12-18T00:00:00Z',
    });
    const plain = readCalibrationFile(JSON.stringify(camera(cam)));
    expect(plain.entries[0]).toEqual(camera(cam));
    expect(calibrationMessageFields(plain.entries[0], '2026-12-18T00:00:00Z')).toMatchObject({ rms: 0, views: 1 });
    expect(readCalibrationFile(writeCalibrationFile(r.entries, 'json')).entries).toEqual(r.entries);
  });

  it('reads the files OpenCV and ROS camera_calibration write', () => {
    for (const [text, format] of [
      [OPENCV_SAMPLE_YAML, 'opencv-yaml'],
      [OPENCV_SAMPLE_XML, 'opencv-xml'],
    ] as const) {
      const r = readCalibrationFile(text);
      expect(r.format).toBe(format);
      expect(r.entries[0]).toEqual({
        width: 640,
        height: 480,
        fx: 535.91573396163199,
        fy: 535.91573396163199,
        cx: 342.28315473308373,
        cy: 235.57082909788173,
        k1: -0.26637260909660682,
        k2: -0.038588898922304653,
        p1: 0.0017831947042852964,
        p2: -0.00028122100441115472,
        k3: 0.23839153080878486,
        rms: 0.39259109564548277,
        views: 15,
        createdAt: new Date('Fri Dec 18 04:53:35 2026').toISOString(),
      });
    }
    const ros = readCalibrationFile(ROS_SAMPLE);
    expect(ros.format).toBe('ros-yaml');
    expect(ros.entries[0]).toEqual({
      width: 640,
      height: 480,
      fx: 628.87306,
      fy: 628.01283,
      cx: 319.36543,
      cy: 232.96432,
      k1: 0.100522,
      k2: -0.211524,
      p1: -0.002039,
      p2: 0.000406,
      k3: 0,
      cameraName: 'narrow_stereo',
    });
  });

  it('writes numbers PyYAML reads as floats (a point and a signed exponent)', () => {
    const text = writeCalibrationFile([{ ...cam, p2: 1e-7, k3: 2e21 }], 'ros-yaml');
    expect(text).toMatch(/data: \[-0\.1, 0\.05, 0\.001, 1\.0e-7, 2\.0e\+21\]/);
    expect(text).toMatch(/camera_matrix:\n {2}rows: 3\n {2}cols: 3\n {2}data: \[1000\.5, 0\.0, 640\.125/);
  });

  it('picks the entry of the stream resolution and says what is wrong when none matches', () => {
    const list = [cam, { ...cam, width: 640, height: 480, cx: 320, cy: 240 }];
    const text = writeCalibrationFile(list, 'json');
    const { entries } = readCalibrationFile(text);
    expect(pickCalibration(entries, { width: 640, height: 480 }).cx).toBe(320);
    expect(() => pickCalibration(entries)).toThrow(/holds 2 calibrations \(1280x720, 640x480\); pass the resolution/);
    expect(() => pickCalibration(entries, { width: 1920, height: 1080 })).toThrow(
      "calibration: no entry for the stream's 1920x1080 (it has 1280x720, 640x480); 1280x720 has the same aspect ratio: stream at that size or calibrate at 1920x1080",
    );
    expect(() => pickCalibration(readCalibrationFile(ROS_SAMPLE).entries, { width: 1280, height: 720 })).toThrow(
      "no entry for the stream's 1280x720 (it is for 640x480); calibrate at this resolution",
    );
    expect(() => writeCalibrationFile(entries, 'ros-yaml')).toThrow(/holds one camera; export one resolution \(got 2\)/);
  });

  it('names the format and the field that is wrong', () => {
    const bad = (t: string) => () => readCalibrationFile(t);
    expect(bad(JSON.stringify({ ...camera(cam), fx: -3 }))).toThrow(/^calibration\.fx: expected a positive focal length/);
    expect(bad(JSON.stringify([camera(cam), { ...camera(cam), p1: null }]))).toThrow(
      /^calibration\[1\]\.p1: expected a finite number, got null/,
    );
    expect(bad(JSON.stringify({ ...camera(cam), views: 'many' }))).toThrow(/calibration\.views: expected a count of views or a list/);
    expect(bad(JSON.stringify({ ...camera(cam), createdAt: 'yesterday' }))).toThrow(/calibration\.createdAt: expected an ISO 8601 date/);
    expect(bad('{oops')).toThrow(/not valid JSON/);
    expect(bad('')).toThrow(/the file is empty/);
    expect(bad(OPENCV_SAMPLE_YAML.replace(/image_width: 640\nimage_height: 480\n/, ''))).toThrow(
      /OpenCV YAML: no image size: expected image_width and image_height/,
    );
    expect(bad(OPENCV_SAMPLE_YAML.replace('rows: 5', 'rows: 4'))).toThrow(
      /OpenCV YAML\.distortion_coefficients: rows × cols = 4 × 1 but data holds 5 numbers/,
    );
    expect(bad(OPENCV_SAMPLE_YAML.replace('camera_matrix', 'cam_mat'))).toThrow(
      /OpenCV YAML: no camera matrix: expected one of camera_matrix/,
    );
    expect(bad(OPENCV_SAMPLE_XML.replace('</opencv_storage>', ''))).toThrow(/OpenCV XML: not valid XML/);
    expect(bad(OPENCV_SAMPLE_XML.replace('0. 3.4228315473308373e+02', 'x 3.4228315473308373e+02'))).toThrow(
      /OpenCV XML\.camera_matrix\.data\[1\]: expected a finite number, got "x"/,
    );
    expect(bad(ROS_SAMPLE.replace('plumb_bob', 'equidistant'))).toThrow(
      /ROS camera_info\.distortion_model: "equidistant" is not supported/,
    );
    expect(bad(ROS_SAMPLE.replace('image_height: 480\n', ''))).toThrow(/ROS camera_info\.image_height: missing/);
    expect(bad(ROS_SAMPLE.replace('data: [1., 0., 0.,', 'data: [0.9, 0., 0.,'))).toThrow(/rectification_matrix: is not the identity/);
    expect(
      bad(
        ROS_SAMPLE.replace('[0.100522, -0.211524, -0.002039, 0.000406, 0.000000]', '[0.1, -0.2, 0, 0, 0, 0.5, 0, 0]').replace(
          'cols: 5',
          'cols: 8',
        ),
      ),
    ).toThrow(/coefficients beyond k3 .* must be 0, got #6 = 0\.5/);
    expect(bad('just some text')).toThrow(/not a calibration file/);
  });

  it('imports nothing but the YAML and XML parsers (no opencv.js, no detector, no DOM, no Node)', () => {
    const dir = new URL('.', import.meta.url);
    for (const name of readdirSync(dir).filter((n) => n.endsWith('.ts') && !n.endsWith('.test.ts'))) {
      const text = readFileSync(new URL(name, dir), 'utf8');
      const specs = [...text.matchAll(/from\s+'([^']+)'|import\(\s*'([^']+)'/g)].map((m) => m[1] ?? m[2]);
      for (const s of specs)
        expect(s.startsWith('./') || s === '../types.ts' || s === 'yaml' || s === 'fast-xml-parser', `${name} imports ${s}`).toBe(true);
    }
  });
});
