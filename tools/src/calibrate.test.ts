import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { beforeAll, describe, expect, it } from 'vitest';
import { encodeJPEG, encodePNG, renderScene, rotationFromTiltYaw } from '@roundel/scene';
import { parseCalibrateArgs } from './calibrate.ts';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const tsx = join(root, 'node_modules', '.bin', 'tsx');
const cli = join(root, 'tools', 'src', 'calibrate.ts');
const run = (args: string[]) => spawnSync(tsx, [cli, ...args], { cwd: root, encoding: 'utf8', timeout: 120_000 });

const cam = { width: 640, height: 480, fx: 600, fy: 600.6, cx: 321.3, cy: 238.2, k1: -0.1, k2: 0.06, p1: 0.0005, p2: -0.0003, k3: 0 };
const poses: [number, number, number, number, number, number][] = [
  // x, y, z, tilt, tilt axis, spin
  [0, 0, 0.55, 0, 0, 0],
  [-0.1, -0.06, 0.6, 0.6, 0.3, 0.2],
  [0.1, -0.06, 0.6, 0.6, 2.0, -0.3],
  [-0.1, 0.06, 0.6, 0.6, 3.5, 1.4],
  [0.1, 0.06, 0.6, 0.6, 5.0, 1.7],
  [0, -0.05, 0.6, 0.5, 1.2, 0.1],
  [0, 0.05, 0.6, 0.5, 4.4, -0.2],
  [-0.08, 0, 0.6, 0.4, 0, 1.6],
  [0.08, 0, 0.6, 0.4, 1.6, 0],
];

let dir: string;
beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'roundel-calib-'));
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
      supersample: 4,
      noiseSigma: 1,
      seed: k + 1,
    });
    const name = join(dir, 'shots', `view${String(k).padStart(2, '0')}.${k % 3 === 2 ? 'jpg' : 'png'}`);
    writeFileSync(name, k % 3 === 2 ? encodeJPEG(f.luma, 640, 480, 95) : encodePNG(f.luma, 640, 480));
  });
  writeFileSync(join(dir, 'shots', 'broken.png'), 'not a png');
  // a second camera resolution: 800 x 600, same poses (first six)
  mkdirSync(join(dir, 'wide'));
  const cam2 = { ...cam, width: 800, height: 600, fx: 750, fy: 750, cx: 399.5, cy: 299.5 };
  poses.slice(0, 6).forEach(([x, y, z, tilt, axis, spin], k) => {
    const f = renderScene({
      camera: cam2,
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
    writeFileSync(join(dir, 'wide', `w${k}.png`), encodePNG(f.luma, 800, 600));
  });
  const blank = renderScene({ camera: cam, objects: [], supersample: 1 });
  writeFileSync(join(dir, 'shots', 'nothing.png'), encodePNG(blank.luma, 640, 480));
});

describe('npm run calibrate', () => {
  it('calibrates a directory of PNG/JPEG views, naming the unreadable and grid-less files', () => {
    const out = join(dir, 'calib.json');
    const r = run(['--cols', '4', '--rows', '11', '--spacing', '0.02', '--out', out, join(dir, 'shots')]);
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toBe('');
    const j = JSON.parse(readFileSync(out, 'utf8'));
    expect(Object.keys(j).slice(0, 14)).toEqual([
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
    expect(j.width).toBe(640);
    expect(Math.abs(j.fx / cam.fx - 1)).toBeLessThan(0.003);
    expect(Math.abs(j.cx - cam.cx)).toBeLessThan(2);
    expect(j.rms).toBeLessThan(0.1);
    expect(j.views.map((v: { image: string }) => v.image)).toEqual(
      poses.map((_, k) => `view${String(k).padStart(2, '0')}.${k % 3 === 2 ? 'jpg' : 'png'}`),
    );
    const rejected = Object.fromEntries(j.rejected.map((x: { image: string; reason: string }) => [x.image, x.reason]));
    expect(rejected['nothing.png']).toMatch(/no dot grid found/);
    expect(rejected['broken.png']).toMatch(/cannot read the image/);
    expect(r.stderr).toMatch(/broken\.png: cannot read/);
  }, 120_000);

  it('writes one calibration per resolution as a JSON list to stdout', () => {
    const r = run([join(dir, 'shots'), join(dir, 'wide')]);
    expect(r.status, r.stderr).toBe(0);
    const j = JSON.parse(r.stdout);
    expect(Array.isArray(j)).toBe(true);
    expect(j.map((c: { width: number; height: number }) => `${c.width}x${c.height}`)).toEqual(['640x480', '800x600']);
    expect(j[1].views).toHaveLength(6);
    expect(Math.abs(j[1].fx / 750 - 1)).toBeLessThan(0.01);
    expect(r.stderr).toMatch(/800x600: 6 views, RMS/);
  }, 120_000);

  it('fails with a clear message and exit code 1 when too few good views remain', () => {
    const r = run([
      '--min-views',
      '5',
      join(dir, 'shots', 'view00.png'),
      join(dir, 'shots', 'view01.png'),
      join(dir, 'shots', 'nothing.png'),
    ]);
    expect(r.status).toBe(1);
    expect(r.stdout).toBe('');
    expect(r.stderr).toMatch(/640x480: too few good views \(2 of 3 images, need 5\)/);
  }, 60_000);

  it('rejects bad options naming them', () => {
    expect(() => parseCalibrateArgs(['--cols', '1', 'x.png'])).toThrow(/--cols: expected an integer in 2\.\.50/);
    expect(() => parseCalibrateArgs(['--spacing', 'abc', 'x.png'])).toThrow(/--spacing: expected a number/);
    expect(() => parseCalibrateArgs(['--bogus'])).toThrow(/unknown option --bogus/);
    expect(() => parseCalibrateArgs([])).toThrow(/no images given/);
    const r = run(['--rows', '2', 'x.png']);
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/--rows: expected an integer in 3\.\.50, got 2/);
  }, 60_000);
});
